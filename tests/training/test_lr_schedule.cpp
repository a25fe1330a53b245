#include <torch/torch.h>

#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/training/lr_schedule.h"
#include "support/catch.h"

using namespace flexmap::training;

TEST_CASE("learning_rate: linear warm-up then cosine to min_lr", "[training][lr_schedule]") {
  const auto o = OptimizerOptions().lr(2e-4).min_lr(1e-5).warmup_iters(100).warmup_ratio(0.25);
  const double lr = 2e-4, min_lr = 1e-5;
  const int64_t max_iters = 1100;
  CHECK(std::abs(learning_rate(o, 0, max_iters, lr) - 0.25 * lr) <= 1e-12);
  CHECK(std::abs(learning_rate(o, 50, max_iters, lr) - 0.625 * lr) <= 1e-12);
  CHECK(std::abs(learning_rate(o, 99, max_iters, lr) - (0.25 + 0.75 * 0.99) * lr) <= 1e-12);
  CHECK(std::abs(learning_rate(o, 100, max_iters, lr) - lr) <= 1e-12);
  CHECK(std::abs(learning_rate(o, 600, max_iters, lr) - (min_lr + lr) / 2) <= 1e-12);
  const double quarter = min_lr + (lr - min_lr) * 0.5 * (1 + std::cos(M_PI * 0.25));
  CHECK(std::abs(learning_rate(o, 350, max_iters, lr) - quarter) <= 1e-12);
  CHECK(std::abs(learning_rate(o, 1100, max_iters, lr) - min_lr) <= 1e-12);
  CHECK(std::abs(learning_rate(o, 5000, max_iters, lr) - min_lr) <= 1e-12);
  // Monotone decreasing after the warm-up.
  for (int64_t s = 100; s < 1100; s += 50)
    CHECK(learning_rate(o, s + 50, max_iters, lr) <= learning_rate(o, s, max_iters, lr));
  // A scaled base lr.
  CHECK(std::abs(learning_rate(o, 100, max_iters, 4e-4) - 4e-4) <= 1e-12);
}

TEST_CASE("learning_rate without warm-up and bad arguments", "[training][lr_schedule]") {
  const auto o = OptimizerOptions().lr(1e-3).min_lr(0.0).warmup_iters(0);
  CHECK(std::abs(learning_rate(o, 0, 10, 1e-3) - 1e-3) <= 1e-12);
  CHECK(std::abs(learning_rate(o, 5, 10, 1e-3) - 0.5e-3) <= 1e-12);
  CHECK_THROWS_AS(learning_rate(o, -1, 10, 1e-3), flexmap::Error);
  CHECK_THROWS_AS(learning_rate(o, 0, 0, 1e-3), flexmap::Error);
}

TEST_CASE("scaled_lr follows the linear scaling rule", "[training][lr_schedule]") {
  CHECK(scaled_lr(OptimizerOptions().lr(2e-4), 7) == 2e-4);  // reference_batch 0: unchanged
  CHECK(std::abs(scaled_lr(OptimizerOptions().lr(2e-4).reference_batch(48), 24) - 1e-4) <= 1e-12);
  CHECK(std::abs(scaled_lr(OptimizerOptions().lr(2e-4).reference_batch(48), 96) - 4e-4) <= 1e-12);
  CHECK_THROWS_AS(scaled_lr(OptimizerOptions().reference_batch(48), 0), flexmap::Error);
}

TEST_CASE("set_learning_rate sets every group", "[training][lr_schedule]") {
  auto a = torch::zeros({2}, torch::requires_grad());
  auto b = torch::zeros({2}, torch::requires_grad());
  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(std::vector<torch::Tensor>{a}, std::make_unique<torch::optim::AdamWOptions>(1e-3));
  groups.emplace_back(std::vector<torch::Tensor>{b}, std::make_unique<torch::optim::AdamWOptions>(2e-3));
  torch::optim::AdamW opt(std::move(groups));
  set_learning_rate(opt, 5e-5);
  for (auto& g : opt.param_groups()) CHECK(g.options().get_lr() == 5e-5);
}
