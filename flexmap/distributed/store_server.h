#pragma once
// A c10d TCP store hosted by this process on a port the kernel picks: what torchrun's agent does
// for its workers. flexmap's --nproc launcher hosts one for its ranks (their MASTER_PORT, with
// TORCHELASTIC_USE_AGENT_STORE=True); tests host one for ranks in threads.
#include <memory>
#include <string>

namespace flexmap::dist {

class StoreServer {
 public:
  // Listens on `host` (loopback by default). Throws flexmap::Error (runtime) when it cannot.
  explicit StoreServer(const std::string& host = "127.0.0.1");
  ~StoreServer();
  StoreServer(const StoreServer&) = delete;
  StoreServer& operator=(const StoreServer&) = delete;

  int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexmap::dist
