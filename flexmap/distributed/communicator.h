#pragma once
// The collectives of a multi-process run, on libtorch's c10d process groups: Gloo on the CPU,
// NCCL on CUDA (when the build has it; docs/distributed.md). Ranks meet at a c10d TCPStore
// (rank 0 hosts it, or the launcher's agent store). Every collective waits at most
// dist.timeout_s; a failure (a rank died: its sockets closed; a rank hangs: the timeout) is a
// flexmap::Error that names this rank and the operation, so no rank waits forever.
//
// One process (world size 1) has a local communicator (Communicator::local()): rank 0 of one, its
// collectives do nothing (a sum over one rank is the rank's own value), so callers have no
// one-process branch and the one-process path does no extra work.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "flexmap/distributed/dist_options.h"
#include "flexmap/distributed/environment.h"

namespace flexmap::dist {

class Communicator {
 public:
  // Joins the process group of `env` (world size > 1): connects to the store (waiting
  // dist.init_timeout_s for every rank), picks the backend for `device` and dist.backend.
  // Throws flexmap::Error (config) for an unavailable backend, (runtime) when the ranks do not meet.
  static std::shared_ptr<Communicator> connect(const DistEnv& env, const DistOptions& options,
                                               const torch::Device& device);
  // One process: rank 0 of 1, backend "local", device the CPU; every collective returns at once.
  static std::shared_ptr<Communicator> local();
  ~Communicator();
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

  int rank() const { return env_.rank; }
  int world_size() const { return env_.world_size; }
  const DistEnv& env() const { return env_; }
  const DistOptions& options() const { return options_; }
  const std::string& backend() const { return backend_; }  // "gloo", "nccl" or "local"
  // Where collective tensors live: the CPU for Gloo, the CUDA device for NCCL.
  const torch::Device& device() const { return comm_device_; }

  // In place: every tensor becomes the sum over ranks (one collective per tensor, in order).
  // Tensors on another device than device() are copied there and back.
  void all_reduce_sum(std::vector<torch::Tensor>& tensors, const std::string& what);
  // A collective under way (start_all_reduce_sum). wait() ends it, or throws as all_reduce_sum
  // does; a handle dropped without wait() lets the collective finish on its own.
  class Pending {
   public:
    Pending() = default;
    void wait();

   private:
    friend class Communicator;
    struct Work;  // the c10d work (communicator.cpp)
    std::shared_ptr<Work> work_;
    Communicator* comm_ = nullptr;
    std::string what_;
  };
  // Starts summing `tensor` over ranks in place and returns at once (the backend's threads do the
  // work): `tensor` must be contiguous on device() and left untouched until the handle's wait().
  // Every rank starts its collectives in the same order.
  Pending start_all_reduce_sum(const torch::Tensor& tensor, std::string what);
  // In place: every tensor becomes root's.
  void broadcast(std::vector<torch::Tensor>& tensors, int root, const std::string& what);
  void barrier(const std::string& what);
  // Root gets every rank's bytes in rank order (its own included); the others get {}.
  std::vector<std::string> gather_bytes(const std::string& bytes, int root, const std::string& what);

 private:
  struct Group;  // the c10d process group and store (communicator.cpp)
  Communicator(DistEnv env, DistOptions options, std::unique_ptr<Group> group, std::string backend,
               torch::Device comm_device);
  // Runs a c10d call and turns its failure into a flexmap::Error naming `what`.
  template <class F> void guarded(const std::string& what, F&& f);

  DistEnv env_;
  DistOptions options_;
  std::unique_ptr<Group> group_;  // nullptr: the local communicator
  std::string backend_;
  torch::Device comm_device_;
};

}  // namespace flexmap::dist
