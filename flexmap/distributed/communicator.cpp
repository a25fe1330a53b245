#include "flexmap/distributed/communicator.h"

// The Gloo process group is compiled only when its headers are there (libgloo-dev on Debian; the
// libtorch 2.x archives ship them). TorchConfig.cmake does not define USE_C10D_GLOO, which the
// header requires.
#if __has_include(<gloo/config.h>)
#define FLEXMAP_HAVE_GLOO 1
#ifndef USE_C10D_GLOO
#define USE_C10D_GLOO 1
#endif
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#endif
#if defined(FLEXMAP_WITH_NCCL)
#ifndef USE_C10D_NCCL
#define USE_C10D_NCCL 1
#endif
#include <c10/cuda/CUDAGuard.h>
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif
// The process-group types (Work, AllreduceOptions, ReduceOp, ...) from their own headers, not
// through a backend's: a libtorch without the gloo headers (some wheels) still compiles this file.
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/csrc/distributed/c10d/Types.hpp>
#include <torch/csrc/distributed/c10d/Work.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/core/text.h"
#include "flexmap/distributed/tcp_store_options.h"

namespace flexmap::dist {
namespace {

using Ms = std::chrono::milliseconds;

Ms to_ms(double seconds) { return Ms(static_cast<int64_t>(seconds * 1000.0)); }

std::string error_text(const std::exception& e) {
  if (const auto* c = dynamic_cast<const c10::Error*>(&e)) return first_line(c->what_without_backtrace());
  return first_line(e.what());
}

// "30 s", "2.5 s"
std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g s", s);
  return buf;
}

bool is_loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

}  // namespace

struct Communicator::Group {
  c10::intrusive_ptr<c10d::Store> store;
  // The concrete group (ProcessGroupGloo / ProcessGroupNCCL): in libtorch 2.x these derive from
  // c10d::Backend, in 1.13 from c10d::ProcessGroup; both have the same collective methods.
#if defined(FLEXMAP_HAVE_GLOO)
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;
#endif
#if defined(FLEXMAP_WITH_NCCL)
  c10::intrusive_ptr<c10d::ProcessGroupNCCL> nccl;
#endif

  template <class F> void call(F&& f) {
#if defined(FLEXMAP_WITH_NCCL)
    if (nccl) {
      f(*nccl);
      return;
    }
#endif
#if defined(FLEXMAP_HAVE_GLOO)
    if (gloo) {
      f(*gloo);
      return;
    }
#endif
    throw runtime_error("distributed", "no process group");
  }
};

Communicator::Communicator(DistEnv env, DistOptions options, std::unique_ptr<Group> group, std::string backend,
                           torch::Device comm_device)
    : env_(std::move(env)),
      options_(std::move(options)),
      group_(std::move(group)),
      backend_(std::move(backend)),
      comm_device_(comm_device) {}

Communicator::~Communicator() = default;

std::shared_ptr<Communicator> Communicator::connect(const DistEnv& env, const DistOptions& options,
                                                    const torch::Device& device) {
  if (!env.distributed()) throw runtime_error("distributed", "connect() needs a world size above 1");
  std::string backend = options.backend();
  if (backend == "auto") backend = device.is_cuda() ? "nccl" : "gloo";
  if (backend == "nccl" && !device.is_cuda()) {
    throw config_error("", "dist.backend", "nccl needs a CUDA device (run.device is '" + device.str() + "')");
  }
#if !defined(FLEXMAP_WITH_NCCL)
  if (backend == "nccl") {
    throw config_error("", "dist.backend",
                       "this build has no NCCL (configure with -DFLEXMAP_WITH_NCCL=ON against a CUDA libtorch); "
                       "dist.backend: gloo runs CUDA training through host copies");
  }
#endif
#if !defined(FLEXMAP_HAVE_GLOO)
  if (backend == "gloo") {
    throw config_error("", "dist.backend", "this build has no Gloo (its headers were not found: libgloo-dev)");
  }
#endif
  const std::string who = env.describe();
  auto group = std::make_unique<Group>();
  try {
    // Meeting: the launcher's agent store, or one hosted by rank 0 that waits for every rank.
    c10d::TCPStoreOptions so = tcp_store_options();
    so.port = static_cast<uint16_t>(env.master_port);
    so.timeout = to_ms(options.init_timeout_s());
    so.isServer = !env.agent_store && env.rank == 0;
    // numWorkers stays unset (the store does not count) with an agent store.
    if (!env.agent_store) so.numWorkers = static_cast<size_t>(env.world_size);
    so.waitWorkers = !env.agent_store;
    auto tcp = c10::make_intrusive<c10d::TCPStore>(env.master_addr, so);
    c10::intrusive_ptr<c10d::Store> store = tcp;
    if (env.agent_store) store = c10::make_intrusive<c10d::PrefixStore>(env.store_prefix, store);
    store = c10::make_intrusive<c10d::PrefixStore>("flexmap_pg", store);
    group->store = store;
  } catch (const std::exception& e) {
    throw runtime_error(
        who, "could not connect to the TCP store " + env.master_addr + ":" + std::to_string(env.master_port) +
                 " within dist.init_timeout_s = " + seconds_text(options.init_timeout_s()) + ": " + error_text(e));
  }
  // Every rank arrives within dist.init_timeout_s (the process group itself would wait its
  // collective timeout, dist.timeout_s, for a missing rank).
  try {
    auto& store = *group->store;
    if (store.add("arrivals", 1) == env.world_size) store.set("all_arrived", std::vector<uint8_t>{1});
    store.wait({"all_arrived"}, to_ms(options.init_timeout_s()));
  } catch (const std::exception& e) {
    int64_t arrived = -1;
    try {
      arrived = group->store->add("arrivals", 0);
    } catch (const std::exception&) {
    }
    throw runtime_error(who, (arrived >= 0 ? "only " + std::to_string(arrived) + " of " : std::string("not all ")) +
                                 std::to_string(env.world_size) + " ranks arrived at the TCP store " + env.master_addr +
                                 ":" + std::to_string(env.master_port) + " within dist.init_timeout_s = " +
                                 seconds_text(options.init_timeout_s()) + ": " + error_text(e));
  }
  torch::Device comm_device(torch::kCPU);
  try {
    if (backend == "gloo") {
#if defined(FLEXMAP_HAVE_GLOO)
      auto opts = c10d::ProcessGroupGloo::Options::create(to_ms(options.timeout_s()));
      if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME"); ifname != nullptr && *ifname != '\0') {
        opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
      } else if (is_loopback(env.master_addr)) {
        opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
      } else {
        opts->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
      }
      opts->threads = 2;
      group->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(group->store, env.rank, env.world_size, opts);
#endif
    } else {
#if defined(FLEXMAP_WITH_NCCL)
      comm_device = device;
      c10::cuda::set_device(device.index());
      auto opts = c10d::ProcessGroupNCCL::Options::create();
      opts->timeout = to_ms(options.timeout_s());
      group->nccl = c10::make_intrusive<c10d::ProcessGroupNCCL>(group->store, env.rank, env.world_size, opts);
#endif
    }
  } catch (const std::exception& e) {
    throw runtime_error(who, "could not create the " + backend + " process group: " + error_text(e));
  }
  auto comm = std::shared_ptr<Communicator>(new Communicator(env, options, std::move(group), backend, comm_device));
  comm->barrier("the first barrier");  // every rank's group is up
  spdlog::info("distributed: {} of a {}-process {} group via {} (store {}:{})", who, env.world_size, backend,
               env.launcher, env.master_addr, env.master_port);
  return comm;
}

std::shared_ptr<Communicator> Communicator::local() {
  return std::shared_ptr<Communicator>(new Communicator(DistEnv{}, DistOptions{}, nullptr, "local", torch::kCPU));
}

template <class F> void Communicator::guarded(const std::string& what, F&& f) {
  try {
    group_->call(std::forward<F>(f));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw runtime_error(env_.describe(), what + " failed: " + error_text(e) +
                                             " (another rank died, hung or took longer than dist.timeout_s = " +
                                             seconds_text(options_.timeout_s()) + "; see its log)");
  }
}

namespace {

// Tensors ready for a collective on `device`, contiguous; copy_back() puts the results into the
// caller's tensors when a copy was needed.
struct Staged {
  std::vector<torch::Tensor> work;
  std::vector<bool> copied;

  Staged(const std::vector<torch::Tensor>& tensors, const torch::Device& device) {
    for (const auto& t : tensors) {
      const bool same = t.device() == device && t.is_contiguous();
      work.push_back(same ? t : t.to(device).contiguous());
      copied.push_back(!same);
    }
  }
  void copy_back(std::vector<torch::Tensor>& tensors) {
    for (size_t i = 0; i < tensors.size(); ++i) {
      if (copied[i]) tensors[i].copy_(work[i]);
    }
  }
};

}  // namespace

void Communicator::all_reduce_sum(std::vector<torch::Tensor>& tensors, const std::string& what) {
  if (!group_) return;  // one rank: the sum is the tensors themselves
  Staged staged(tensors, comm_device_);
  guarded(what, [&](auto& pg) {
    for (auto& t : staged.work) {
      std::vector<at::Tensor> one = {t};
      c10d::AllreduceOptions o;
      o.reduceOp = c10d::ReduceOp::SUM;
      pg.allreduce(one, o)->wait();
    }
  });
  staged.copy_back(tensors);
}

struct Communicator::Pending::Work {
  c10::intrusive_ptr<c10d::Work> work;
};

Communicator::Pending Communicator::start_all_reduce_sum(const torch::Tensor& tensor, std::string what) {
  if (!group_) return {};  // one rank: nothing to wait for
  if (tensor.device() != comm_device_ || !tensor.is_contiguous()) {
    throw runtime_error(env_.describe(), what + ": an asynchronous all-reduce needs a contiguous tensor on " +
                                             comm_device_.str() + " (got " + tensor.device().str() + ")");
  }
  Pending p;
  p.comm_ = this;
  p.what_ = std::move(what);
  p.work_ = std::make_shared<Pending::Work>();
  guarded(p.what_, [&](auto& pg) {
    std::vector<at::Tensor> one = {tensor};
    c10d::AllreduceOptions o;
    o.reduceOp = c10d::ReduceOp::SUM;
    p.work_->work = pg.allreduce(one, o);
  });
  return p;
}

void Communicator::Pending::wait() {
  if (!work_ || !work_->work) return;
  auto work = std::move(work_->work);
  work_.reset();
  comm_->guarded(what_, [&](auto&) { work->wait(); });
}

void Communicator::broadcast(std::vector<torch::Tensor>& tensors, int root, const std::string& what) {
  if (!group_) return;
  Staged staged(tensors, comm_device_);
  guarded(what, [&](auto& pg) {
    for (auto& t : staged.work) {
      std::vector<at::Tensor> one = {t};
      c10d::BroadcastOptions o;
      o.rootRank = root;
      pg.broadcast(one, o)->wait();
    }
  });
  staged.copy_back(tensors);
}

void Communicator::barrier(const std::string& what) {
  if (!group_) return;
  guarded(what, [&](auto& pg) {
    c10d::BarrierOptions o;
    o.timeout = to_ms(options_.timeout_s());
    pg.barrier(o)->wait();
  });
}

std::vector<std::string> Communicator::gather_bytes(const std::string& bytes, int root, const std::string& what) {
  if (!group_) return {bytes};
  const int w = env_.world_size;
  // Every rank's size, then the bytes padded to the largest.
  std::vector<torch::Tensor> sizes = {torch::zeros({w}, torch::kInt64)};
  sizes[0][env_.rank] = static_cast<int64_t>(bytes.size());
  all_reduce_sum(sizes, what + " (sizes)");
  const auto size_of = sizes[0].to(torch::kCPU);
  int64_t longest = 0;
  for (int r = 0; r < w; ++r) longest = std::max(longest, size_of[r].item<int64_t>());
  auto mine = torch::zeros({std::max<int64_t>(longest, 1)}, torch::kUInt8);
  std::memcpy(mine.data_ptr<uint8_t>(), bytes.data(), bytes.size());
  std::vector<at::Tensor> input = {mine.to(comm_device_)};
  std::vector<std::vector<at::Tensor>> output;
  if (env_.rank == root) {
    output.emplace_back();
    for (int r = 0; r < w; ++r) output.back().push_back(torch::empty_like(input[0]));
  }
  guarded(what, [&](auto& pg) {
    c10d::GatherOptions o;
    o.rootRank = root;
    pg.gather(output, input, o)->wait();
  });
  std::vector<std::string> out;
  if (env_.rank != root) return out;
  for (int r = 0; r < w; ++r) {
    const auto t = output[0][static_cast<size_t>(r)].to(torch::kCPU);
    out.emplace_back(reinterpret_cast<const char*>(t.data_ptr<uint8_t>()),
                     static_cast<size_t>(size_of[r].item<int64_t>()));
  }
  return out;
}

}  // namespace flexmap::dist
