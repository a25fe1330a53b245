#include "flexmap/model/vggt/blas_threads.h"

#include <dlfcn.h>

namespace flexmap::model::vggt {
namespace {

using SetFn = void (*)(int);
using GetFn = int (*)();

struct OpenBlas {
  SetFn set = nullptr;
  GetFn get = nullptr;
  OpenBlas() {
    set = reinterpret_cast<SetFn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    get = reinterpret_cast<GetFn>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  }
};

const OpenBlas& openblas() {
  static const OpenBlas lib;
  return lib;
}

}  // namespace

bool ScopedBlasThreads::available() { return openblas().set != nullptr && openblas().get != nullptr; }

ScopedBlasThreads::ScopedBlasThreads(int threads) {
  if (!available()) return;
  previous_ = openblas().get();
  if (previous_ == threads) return;
  openblas().set(threads);
  active_ = true;
}

ScopedBlasThreads::~ScopedBlasThreads() {
  if (active_) openblas().set(previous_);
}

}  // namespace flexmap::model::vggt
