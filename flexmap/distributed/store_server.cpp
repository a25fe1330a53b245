#include "flexmap/distributed/store_server.h"

#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "flexmap/core/error.h"
#include "flexmap/distributed/tcp_store_options.h"

namespace flexmap::dist {

struct StoreServer::Impl {
  c10::intrusive_ptr<c10d::TCPStore> store;
};

StoreServer::StoreServer(const std::string& host) : impl_(std::make_unique<Impl>()) {
  c10d::TCPStoreOptions so = tcp_store_options();
  so.port = 0;  // the kernel picks a free one
  so.isServer = true;
  so.waitWorkers = false;
  try {
    impl_->store = c10::make_intrusive<c10d::TCPStore>(host, so);
  } catch (const std::exception& e) {
    throw runtime_error("TCP store", "cannot listen on " + host + ": " + e.what());
  }
}

StoreServer::~StoreServer() = default;

int StoreServer::port() const { return impl_->store->getPort(); }

}  // namespace flexmap::dist
