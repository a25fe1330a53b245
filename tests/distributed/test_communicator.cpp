#include <atomic>
#include <chrono>
#include <string>

#include "flexmap/core/error.h"
#include "flexmap/distributed/gradient_buckets.h"
#include "support/catch.h"
#include "support/dist_test_support.h"

using namespace flexmap;
using flexmap::testing::run_ranks;

TEST_CASE("collectives of three ranks on Gloo", "[distributed][communicator]") {
  run_ranks(3, [](int rank, dist::Communicator& comm) {
    RANK_CHECK(comm.rank() == rank);
    RANK_CHECK(comm.world_size() == 3);
    RANK_CHECK(comm.backend() == "gloo");
    // Sum of float32 and float64 tensors, a non-contiguous one among them.
    std::vector<torch::Tensor> t = {torch::full({5}, static_cast<float>(rank + 1)),
                                    torch::arange(6, torch::kFloat64).reshape({2, 3}).t() * (rank + 1)};
    comm.all_reduce_sum(t, "the test's all-reduce");
    RANK_CHECK(torch::equal(t[0], torch::full({5}, 6.0f)));
    RANK_CHECK(torch::equal(t[1], torch::arange(6, torch::kFloat64).reshape({2, 3}).t() * 6));
    // Broadcast from rank 2.
    std::vector<torch::Tensor> b = {torch::full({3}, static_cast<double>(rank), torch::kFloat64)};
    comm.broadcast(b, 2, "the test's broadcast");
    RANK_CHECK(torch::equal(b[0], torch::full({3}, 2.0, torch::kFloat64)));
    comm.barrier("the test's barrier");
    // Bytes of different lengths (rank 1 sends none) gathered in rank order on rank 0.
    const std::string mine = rank == 1 ? "" : std::string(static_cast<size_t>(1000 * rank + 3), char('a' + rank));
    const auto all = comm.gather_bytes(mine, 0, "the test's gather");
    if (rank == 0) {
      RANK_REQUIRE(all.size() == 3);
      RANK_CHECK(all[0] == "aaa");
      RANK_CHECK(all[1].empty());
      RANK_CHECK(all[2] == std::string(2003, 'c'));
    } else {
      RANK_CHECK(all.empty());
    }
  });
}

TEST_CASE("a rank that leaves makes the others' collective fail with an error naming them",
          "[distributed][communicator]") {
  const auto start = std::chrono::steady_clock::now();
  try {
    run_ranks(2, [](int rank, dist::Communicator& comm) {
      std::vector<torch::Tensor> t = {torch::ones({4})};
      comm.all_reduce_sum(t, "the first all-reduce");
      if (rank == 1) return;  // its communicator is destroyed: the sockets close
      comm.all_reduce_sum(t, "the all-reduce of step 2's loss");
    });
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::kRuntime);
    CHECK_THAT(e.what(), Catch::StartsWith("rank 0/2 (local 0/2): the all-reduce of step 2's loss failed: ") &&
                             Catch::Contains("another rank died, hung or took longer than dist.timeout_s = 20 s"));
  }
  // Well before the 20 s timeout: a closed connection is seen at once.
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(15));
}

TEST_CASE("a rank that hangs makes the others fail after dist.timeout_s", "[distributed][communicator]") {
  std::atomic<bool> released{false};
  const auto start = std::chrono::steady_clock::now();
  try {
    run_ranks(
        2,
        [&](int rank, dist::Communicator& comm) {
          if (rank == 1) {  // alive, but never joins the collective
            while (!released) std::this_thread::sleep_for(std::chrono::milliseconds(10));
            return;
          }
          std::vector<torch::Tensor> t = {torch::ones({4})};
          try {
            comm.all_reduce_sum(t, "the all-reduce of gradient bucket 1/1");
          } catch (...) {
            released = true;
            throw;
          }
          released = true;
        },
        flexmap::testing::fast_options(2.0));
    FAIL("no error");
  } catch (const Error& e) {
    CHECK_THAT(e.what(), Catch::StartsWith("rank 0/2 (local 0/2): the all-reduce of gradient bucket 1/1 failed: ") &&
                             Catch::Contains("dist.timeout_s = 2 s"));
  }
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(waited >= 1.9);
  CHECK(waited < 12);
}

TEST_CASE("a rank that never arrives fails the meeting after dist.init_timeout_s", "[distributed][communicator]") {
  const dist::StoreServer server;
  const auto start = std::chrono::steady_clock::now();
  try {
    dist::Communicator::connect(flexmap::testing::thread_rank_env(0, 2, server.port(), "/lonely"),
                                flexmap::testing::fast_options(20, 1.5), torch::Device(torch::kCPU));
    FAIL("no error");
  } catch (const Error& e) {
    CHECK_THAT(e.what(), Catch::StartsWith("rank 0/2 (local 0/2): only 1 of 2 ranks arrived at the TCP store "
                                           "127.0.0.1:" +
                                           std::to_string(server.port()) + " within dist.init_timeout_s = 1.5 s"));
  }
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(waited >= 1.4);
  CHECK(waited < 10);
}

TEST_CASE("backend choices", "[distributed][communicator]") {
  const auto env = flexmap::testing::thread_rank_env(0, 2, 1, "/x");
  dist::DistOptions o;
  o.backend("nccl");
  CHECK_THROWS_WITH(dist::Communicator::connect(env, o, torch::Device(torch::kCPU)),
                    Catch::Contains("dist.backend: nccl needs a CUDA device"));
  dist::DistEnv one;
  CHECK_THROWS_WITH(dist::Communicator::connect(one, o, torch::Device(torch::kCPU)),
                    Catch::Contains("needs a world size above 1"));
}

TEST_CASE("the local communicator: one rank whose collectives leave every tensor as it is",
          "[distributed][communicator]") {
  const auto comm = dist::Communicator::local();
  CHECK(comm->rank() == 0);
  CHECK(comm->world_size() == 1);
  CHECK(comm->backend() == "local");
  std::vector<torch::Tensor> t = {torch::arange(6, torch::kFloat64).reshape({2, 3}).t()};
  const auto before = t[0].clone();
  comm->all_reduce_sum(t, "the test's all-reduce");
  CHECK(torch::equal(t[0], before));
  comm->broadcast(t, 0, "the test's broadcast");
  CHECK(torch::equal(t[0], before));
  comm->barrier("the test's barrier");
  auto pending = comm->start_all_reduce_sum(torch::ones({3}), "the test's asynchronous all-reduce");
  pending.wait();
  CHECK(comm->gather_bytes("abc", 0, "the test's gather") == std::vector<std::string>{"abc"});
  // Gradient buckets over one rank: the gradients stay as backward left them, none is created.
  std::vector<torch::Tensor> params = {torch::zeros({4}).requires_grad_(true), torch::zeros({2}).requires_grad_(true)};
  params[0].mutable_grad() = torch::arange(4, torch::kFloat32);
  dist::GradientBuckets buckets(params, 0.1, /*overlap=*/true, comm->world_size());
  CHECK(buckets.num_buckets() == 0);
  buckets.arm(*comm);
  buckets.all_reduce(*comm);
  CHECK(torch::equal(params[0].grad(), torch::arange(4, torch::kFloat32)));
  CHECK(!params[1].grad().defined());
}
