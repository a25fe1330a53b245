#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/core/threading/parallel_chunks.h"
#include "flexmap/model/layers/small_matmul.h"
#include "support/catch.h"

using namespace flexmap::model;

namespace {

// Forward and both gradients of small_matmul against torch::matmul on the same inputs.
void check_against_matmul(const torch::Tensor& a0, const torch::Tensor& b0, double tol) {
  const auto a = a0.detach().clone().requires_grad_(true), b = b0.detach().clone().requires_grad_(true);
  const auto ar = a0.detach().clone().requires_grad_(true), br = b0.detach().clone().requires_grad_(true);
  const auto c = small_matmul(a, b), cr = torch::matmul(ar, br);
  REQUIRE(c.sizes() == cr.sizes());
  CHECK(c.is_contiguous());
  CHECK((c - cr).abs().max().item<double>() < tol);
  const auto w = torch::randn_like(cr);  // a random upstream gradient
  (c * w).sum().backward();
  (cr * w).sum().backward();
  CHECK((a.grad() - ar.grad()).abs().max().item<double>() < tol);
  CHECK((b.grad() - br.grad()).abs().max().item<double>() < tol);
}

}  // namespace

TEST_CASE("small_matmul: products and gradients equal torch::matmul", "[model][small_matmul]") {
  torch::manual_seed(3);
  SECTION("the decoder's shapes, float") {
    check_against_matmul(torch::randn({6, 4, 20, 16}), torch::randn({6, 4, 16, 20}), 2e-5);
  }
  SECTION("scores times values, float") {
    check_against_matmul(torch::randn({648, 25, 25}), torch::randn({648, 25, 16}), 2e-5);
  }
  SECTION("double, odd sizes") {
    check_against_matmul(torch::randn({5, 3, 7, 2}, torch::kFloat64), torch::randn({5, 3, 2, 9}, torch::kFloat64),
                         1e-12);
  }
  SECTION("non-contiguous inputs: permuted views and a transposed key") {
    const auto qkv = torch::randn({6, 20, 3, 4, 16}).permute({2, 0, 3, 1, 4});  // [3, BS, M, Q, d]
    check_against_matmul(qkv[0], qkv[1].transpose(-2, -1), 2e-5);
  }
  SECTION("one matrix, one row") { check_against_matmul(torch::randn({1, 1, 8}), torch::randn({1, 8, 3}), 2e-5); }
  SECTION("larger than kSmallMatmulMaxWork: torch::matmul") {
    check_against_matmul(torch::randn({2, 150, 16}), torch::randn({2, 16, 150}), 2e-5);
  }
}

TEST_CASE("small_matmul: runs on several threads and from inside a parallel region", "[model][small_matmul]") {
  torch::manual_seed(4);
  const int before = torch::get_num_threads();
  torch::set_num_threads(2);
  const auto a = torch::randn({480, 20, 16}), b = torch::randn({480, 16, 20});  // above the serial work limit
  const auto c = small_matmul(a, b);
  std::vector<torch::Tensor> halves(2);  // each half from its own thread of a region: serial inside
  flexmap::threading::parallel_chunks(2, 2, [&](int64_t i, int64_t, int64_t) {
    halves[i] = small_matmul(a.narrow(0, 240 * i, 240), b.narrow(0, 240 * i, 240));
  });
  torch::set_num_threads(before);
  const auto ref = torch::matmul(a, b);
  CHECK((c - ref).abs().max().item<float>() < 2e-5f);
  CHECK((torch::cat(halves) - ref).abs().max().item<float>() < 2e-5f);
}

TEST_CASE("small_matmul: a gradient only for the input that needs one", "[model][small_matmul]") {
  const auto a = torch::randn({4, 5, 6}).requires_grad_(true), b = torch::randn({4, 6, 7});
  small_matmul(a, b).sum().backward();
  REQUIRE(a.grad().defined());
  CHECK((a.grad() - torch::ones({4, 5, 7}).matmul(b.transpose(-2, -1))).abs().max().item<float>() < 1e-5f);
  CHECK_FALSE(b.grad().defined());
}

TEST_CASE("small_matmul: mismatched operands name both shapes", "[model][small_matmul]") {
  CHECK_THROWS_WITH(small_matmul(torch::randn({2, 3, 4}), torch::randn({2, 5, 6})),
                    Catch::Contains("small_matmul") && Catch::Contains("[2, 3, 4]") && Catch::Contains("[2, 5, 6]"));
  CHECK_THROWS_WITH(small_matmul(torch::randn({2, 3, 4}), torch::randn({3, 4, 6})),
                    Catch::Contains("equal leading dims"));
  CHECK_THROWS_AS(small_matmul(torch::randn({3, 4}), torch::randn({4, 6})), flexmap::Error);
}
