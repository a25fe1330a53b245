#pragma once
// The TCP store options every store of the project starts from (communicator.cpp, store_server.cpp).
// The server runs c10d's classic backend on every libtorch. From libtorch 2.4 on, TCPStoreOptions
// asks for the libuv backend by default (useLibUV = true), and a libtorch built without libuv (Debian's
// 2.6 and 2.14) then refuses to listen ("use_libuv was requested but PyTorch was built without libuv
// support"). The classic backend serves the same protocol; libuv only speeds up stores of thousands
// of ranks. A torchrun agent store is made by torchrun itself (its USE_LIBUV setting).

#include <torch/version.h>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

namespace flexmap::dist {

inline c10d::TCPStoreOptions tcp_store_options() {
  c10d::TCPStoreOptions so;
#if TORCH_VERSION_MAJOR > 2 || (TORCH_VERSION_MAJOR == 2 && TORCH_VERSION_MINOR >= 4)
  so.useLibUV = false;
#endif
  return so;
}

}  // namespace flexmap::dist
