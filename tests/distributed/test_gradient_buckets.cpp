#include "flexmap/distributed/gradient_buckets.h"
#include "support/catch.h"
#include "support/dist_test_support.h"

using namespace flexmap;

namespace {

// Five parameters: float32 of 3000, 10, 70000 elements, a float64 one and one no rank uses.
std::vector<torch::Tensor> make_parameters() {
  std::vector<torch::Tensor> p = {torch::zeros({3000}), torch::zeros({2, 5}), torch::zeros({700, 100}),
                                  torch::zeros({4}, torch::kFloat64), torch::zeros({3})};
  for (auto& t : p) t.requires_grad_(true);
  return p;
}

}  // namespace

TEST_CASE("gradient buckets sum every gradient over the ranks", "[distributed][buckets]") {
  flexmap::testing::run_ranks(2, [](int rank, dist::Communicator& comm) {
    auto params = make_parameters();
    // 0.1 MB buckets: the 3000 + 10 floats share one, the 70000 take another, float64 its own.
    dist::GradientBuckets buckets(params, 0.1, /*overlap=*/false, comm.world_size());
    RANK_CHECK(buckets.num_buckets() == 3);
    RANK_CHECK(buckets.bytes() == (3000 + 10 + 70000) * 4 + 4 * 8 + 3 * 4);
    const double r = rank + 1;
    params[0].mutable_grad() = torch::full({3000}, r);
    params[2].mutable_grad() = torch::arange(70000, torch::kFloat32).reshape({700, 100}) * r;
    params[3].mutable_grad() = torch::full({4}, 0.5 * r, torch::kFloat64);
    // Parameter 1 has a gradient on rank 1 only; parameter 4 on no rank.
    if (rank == 1) params[1].mutable_grad() = torch::full({2, 5}, 7.0f);
    buckets.all_reduce(comm);
    RANK_CHECK(torch::equal(params[0].grad(), torch::full({3000}, 3.0f)));
    RANK_CHECK(torch::equal(params[1].grad(), torch::full({2, 5}, 7.0f)));  // zeros from rank 0
    RANK_CHECK(torch::equal(params[2].grad(), torch::arange(70000, torch::kFloat32).reshape({700, 100}) * 3));
    RANK_CHECK(torch::equal(params[3].grad(), torch::full({4}, 1.5, torch::kFloat64)));
    RANK_CHECK_FALSE(params[4].grad().defined());  // as in one process: AdamW skips it
  });
}

namespace {

// A chain of 6 linear layers and a side head (any initial weights: each rank compares its own
// net's two ways); rank 1 alone uses the side head, so its parameters
// have a gradient on one rank only. Parameters in registration order: chain, then side head.
struct Net {
  std::vector<torch::nn::Linear> chain;
  torch::nn::Linear side{nullptr};
  std::vector<torch::Tensor> parameters;
  Net() {
    for (int l = 0; l < 6; ++l) chain.emplace_back(torch::nn::Linear(64, 64));
    side = torch::nn::Linear(64, 1);
    for (auto& l : chain) {
      for (auto& p : l->parameters()) parameters.push_back(p);
    }
    for (auto& p : side->parameters()) parameters.push_back(p);
  }
  torch::Tensor loss(int rank) {
    // No generator: the ranks are threads of one process and would share its state.
    auto x = torch::sin(torch::arange(8 * 64, torch::kFloat32).reshape({8, 64}) * (0.1 * (rank + 1)));
    for (auto& l : chain) x = torch::tanh(l->forward(x));
    auto loss = x.pow(2).mean();
    if (rank == 1) loss = loss + side->forward(x).mean();
    return loss;
  }
};

std::vector<torch::Tensor> grads(const std::vector<torch::Tensor>& params) {
  std::vector<torch::Tensor> g;
  for (const auto& p : params) g.push_back(p.grad().defined() ? p.grad().clone() : torch::Tensor());
  return g;
}

}  // namespace

TEST_CASE("overlapped buckets start during backward and sum exactly as after it", "[distributed][buckets]") {
  flexmap::testing::run_ranks(2, [](int rank, dist::Communicator& comm) {
    Net net;
    // 64 x 64 floats = 16 KiB per weight: 0.01 MB buckets hold one layer each, in reverse (the
    // side head shares the last layer's).
    dist::GradientBuckets after(net.parameters, 0.01, /*overlap=*/false, comm.world_size());
    dist::GradientBuckets overlapped(net.parameters, 0.01, /*overlap=*/true, comm.world_size());
    RANK_CHECK(after.num_buckets() == 6);
    RANK_CHECK(overlapped.num_buckets() == 6);

    net.loss(rank).backward();
    after.all_reduce(comm);
    const auto expected = grads(net.parameters);
    for (auto& p : net.parameters) p.mutable_grad() = torch::Tensor();

    for (int step = 0; step < 2; ++step) {  // twice: the hooks re-arm
      overlapped.arm(comm);
      net.loss(rank).backward();
      overlapped.all_reduce(comm);
      // Rank 0 has no gradient for the side head (the first bucket) and starts nothing early;
      // rank 1 starts buckets while backward runs.
      RANK_CHECK(overlapped.started_during_backward() == (rank == 1 ? 6 : 0));
      const auto got = grads(net.parameters);
      for (size_t i = 0; i < got.size(); ++i) {
        RANK_REQUIRE(got[i].defined() == expected[i].defined());
        RANK_CHECK(torch::equal(got[i], expected[i]));  // bit for bit
      }
      for (auto& p : net.parameters) p.mutable_grad() = torch::Tensor();
    }
    // The side head's gradients: rank 1's alone (zeros from rank 0), on both ranks.
    RANK_CHECK(expected[expected.size() - 1].defined());

    // A backward without arm() leaves the hooks idle, and all_reduce() says what was missed.
    net.loss(rank).backward();
    RANK_CHECK_THROWS_WITH(overlapped.all_reduce(comm), Catch::Contains("without arm() before backward"));
  });
}
