#include <catch2/catch.hpp>

#include "dist_test_support.h"
#include "flexmap/distributed/gradient_buckets.h"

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
    dist::GradientBuckets buckets(params, 0.1);
    CHECK(buckets.num_buckets() == 3);
    CHECK(buckets.bytes() == (3000 + 10 + 70000) * 4 + 4 * 8 + 3 * 4);
    const double r = rank + 1;
    params[0].mutable_grad() = torch::full({3000}, r);
    params[2].mutable_grad() = torch::arange(70000, torch::kFloat32).reshape({700, 100}) * r;
    params[3].mutable_grad() = torch::full({4}, 0.5 * r, torch::kFloat64);
    // Parameter 1 has a gradient on rank 1 only; parameter 4 on no rank.
    if (rank == 1) params[1].mutable_grad() = torch::full({2, 5}, 7.0f);
    buckets.all_reduce(comm);
    CHECK(torch::equal(params[0].grad(), torch::full({3000}, 3.0f)));
    CHECK(torch::equal(params[1].grad(), torch::full({2, 5}, 7.0f)));  // zeros from rank 0
    CHECK(torch::equal(params[2].grad(), torch::arange(70000, torch::kFloat32).reshape({700, 100}) * 3));
    CHECK(torch::equal(params[3].grad(), torch::full({4}, 1.5, torch::kFloat64)));
    CHECK_FALSE(params[4].grad().defined());  // as in one process: AdamW skips it
  });
}
