#pragma once
// Ranks of a process group in threads of one test process, meeting at a store this process hosts
// (as flexmap_train --nproc does), on loopback Gloo.
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "flexmap/distributed/communicator.h"
#include "flexmap/distributed/store_server.h"
#include "support/catch.h"

namespace flexmap::testing {

// Catch2's assertions are not thread-safe (Catch2 3.7 aborts when two threads assert at once): a
// rank's body asserts through RANK_CHECK and its kin, which hold one lock for the assertion. Never
// put a collective inside one: the other ranks would wait for the lock's holder.
inline std::mutex& assertion_mutex() {
  static std::mutex m;
  return m;
}
#define FLEXMAP_RANK_ASSERT(ASSERTION, ...)                                                    \
  do {                                                                                         \
    const std::lock_guard<std::mutex> rank_assert_lock(::flexmap::testing::assertion_mutex()); \
    ASSERTION(__VA_ARGS__);                                                                    \
  } while (false)
#define RANK_CHECK(...) FLEXMAP_RANK_ASSERT(CHECK, __VA_ARGS__)
#define RANK_CHECK_FALSE(...) FLEXMAP_RANK_ASSERT(CHECK_FALSE, __VA_ARGS__)
#define RANK_REQUIRE(...) FLEXMAP_RANK_ASSERT(REQUIRE, __VA_ARGS__)
#define RANK_CHECK_THROWS_WITH(...) FLEXMAP_RANK_ASSERT(CHECK_THROWS_WITH, __VA_ARGS__)

inline dist::DistEnv thread_rank_env(int rank, int world, int port, const std::string& prefix) {
  dist::DistEnv e;
  e.rank = e.local_rank = rank;
  e.world_size = e.local_world_size = world;
  e.master_addr = "127.0.0.1";
  e.master_port = port;
  e.agent_store = true;
  e.store_prefix = prefix;
  e.launcher = "test";
  return e;
}

inline dist::DistOptions fast_options(double timeout_s = 20, double init_timeout_s = 20) {
  dist::DistOptions o;
  o.timeout_s(timeout_s);
  o.init_timeout_s(init_timeout_s);
  return o;
}

// Runs body(rank, communicator) on `world` threads, each its own rank; rethrows the first
// exception (lowest rank) after all threads ended.
inline void run_ranks(int world, const std::function<void(int, dist::Communicator&)>& body,
                      const dist::DistOptions& options = fast_options()) {
  static int attempt = 0;
  const dist::StoreServer server;
  const std::string prefix = "/test/" + std::to_string(attempt++);
  std::vector<std::exception_ptr> errors(static_cast<size_t>(world));
  std::vector<std::thread> threads;
  for (int r = 0; r < world; ++r) {
    threads.emplace_back([&, r] {
      try {
        auto comm = dist::Communicator::connect(thread_rank_env(r, world, server.port(), prefix), options,
                                                torch::Device(torch::kCPU));
        body(r, *comm);
      } catch (...) {
        errors[static_cast<size_t>(r)] = std::current_exception();
      }
    });
  }
  for (auto& t : threads) t.join();
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace flexmap::testing
