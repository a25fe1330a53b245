#include <torch/torch.h>

#include <chrono>
#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/training/losses.h"
#include "support/catch.h"
#include "support/view_elements.h"

using flexmap::geometry::ViewElement;
using namespace flexmap::training;

namespace {

// A non-square range, so the direction loss sees metres, not normalised units.
const std::vector<double> kRange = {-15, -30, 15, 30};

ViewElement element_uv(int cls, const std::vector<std::pair<double, double>>& uv, bool closed) {
  return flexmap::testing::element_uv(cls, uv, closed, kRange);
}

// Sigmoid focal loss of one logit against t in {0, 1}, in double (gamma 2, alpha 0.25).
double focal(double x, double t) {
  const double p = 1 / (1 + std::exp(-x));
  const double ce = -(t * std::log(p) + (1 - t) * std::log(1 - p));
  const double one_minus_pt = t * (1 - p) + (1 - t) * p;
  return ce * one_minus_pt * one_minus_pt * (0.25 * t + 0.75 * (1 - t));
}

// 1 - cos of two 2D vectors.
double one_minus_cos(double ax, double ay, double bx, double by) {
  return 1 - (ax * bx + ay * by) / std::sqrt((ax * ax + ay * ay) * (bx * bx + by * by));
}

// Three views with 2, 0 and 1 GT elements (contexts "a", "b", "c"), P = 4.
std::vector<ViewTargets> three_views() {
  std::vector<ViewTargets> targets;
  targets.push_back(build_view_targets({element_uv(0, {{0.1, 0.1}, {0.2, 0.3}, {0.4, 0.4}, {0.5, 0.6}}, false),
                                        element_uv(1, {{0.5, 0.5}, {0.7, 0.5}, {0.6, 0.8}, {0.5, 0.5}}, true)},
                                       kRange, 4, "a"));
  targets.push_back(build_view_targets({}, kRange, 4, "b"));
  targets.push_back(
      build_view_targets({element_uv(2, {{0.9, 0.1}, {0.8, 0.3}, {0.7, 0.5}, {0.6, 0.9}}, false)}, kRange, 4, "c"));
  return targets;
}

}  // namespace

TEST_CASE("sigmoid_focal_loss matches the formula", "[training][losses]") {
  const auto x = torch::tensor({-3.0, -0.5, 0.0, 0.7, 4.0}, torch::kFloat32);
  const auto t = torch::tensor({0.0, 1.0, 0.0, 1.0, 0.0}, torch::kFloat32);
  const auto l = sigmoid_focal_loss(x, t, 2.0, 0.25);
  for (int64_t i = 0; i < 5; ++i)
    CHECK(std::abs(l[i].item<double>() - focal(x[i].item<double>(), t[i].item<double>())) <= 1e-6);
}

TEST_CASE("compute_loss terms by hand: 2 queries, 1 GT, P = 3", "[training][losses]") {
  const std::vector<std::pair<double, double>> gt = {{0.1, 0.2}, {0.3, 0.4}, {0.5, 0.6}};
  const std::vector<ViewTargets> targets = {build_view_targets({element_uv(1, gt, false)}, kRange, 3, "tok")};
  // Query 0 far from the GT, query 1 close to its forward ordering.
  const auto logits = torch::tensor({-1.0, 0.3, 0.7, 0.2, -0.4, 1.0}, torch::kFloat32).view({1, 1, 1, 2, 3});
  const auto points = torch::tensor({0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.12, 0.2, 0.3, 0.45, 0.5, 0.6}, torch::kFloat32)
                          .view({1, 1, 1, 2, 3, 2});
  const auto terms = compute_loss(logits, points, targets, {"tok"}, LossOptions(), kRange);
  const double cls = focal(-1.0, 0) + focal(0.3, 0) + focal(0.7, 0) + focal(0.2, 0) + focal(-0.4, 1) + focal(1.0, 0);
  const double pts = 0.02 + 0.05;
  // Segments in metres (x * 30, y * 60): pred (0.18, 0.25), (0.2, 0.15); GT (0.2, 0.2) twice.
  const double dir =
      one_minus_cos(0.18 * 30, 0.25 * 60, 0.2 * 30, 0.2 * 60) + one_minus_cos(0.2 * 30, 0.15 * 60, 0.2 * 30, 0.2 * 60);
  REQUIRE(terms.cls.size() == 1);
  CHECK(std::abs(terms.cls[0] - cls) <= 1e-6);
  CHECK(std::abs(terms.pts[0] - pts) <= 1e-6);
  CHECK(std::abs(terms.dir[0] - dir) <= 1e-6);
  CHECK(std::abs(terms.total.item<double>() - (3.0 * cls + 4.0 * pts + 0.05 * dir)) <= 1e-5);
  CHECK(terms.num_gt == 1);
  // The direction term differs from the one in normalised units (the range is not square).
  const double dir_normalised = one_minus_cos(0.18, 0.25, 0.2, 0.2) + one_minus_cos(0.2, 0.15, 0.2, 0.2);
  CHECK(std::abs(dir - dir_normalised) > 1e-3);
}

TEST_CASE("compute_loss: the target of a closed ring is its best shift", "[training][losses]") {
  const std::vector<std::pair<double, double>> ring = {{0.2, 0.2}, {0.5, 0.2}, {0.6, 0.5}, {0.3, 0.7}, {0.2, 0.2}};
  const auto t = build_view_targets({element_uv(1, ring, true)}, kRange, 5, "tok");
  const auto pred = t.orderings[0][6].view({1, 1, 1, 1, 5, 2});  // reversed, rolled by 2
  const auto logits = torch::tensor({-2.0, 2.0, -2.0}).view({1, 1, 1, 1, 3});
  const auto terms = compute_loss(logits, pred, {t}, {}, LossOptions(), kRange);
  CHECK(terms.pts[0] <= 1e-7);
  CHECK(terms.dir[0] <= 1e-6);
  CHECK((pred.view({5, 2}) - t.orderings[0][0]).abs().sum().item<double>() > 0.5);  // ordering 0 is not it
}

TEST_CASE("compute_loss without GT has only the focal negative term", "[training][losses]") {
  const auto logits = torch::tensor({0.5, -1.0, 2.0, -3.0, 0.0, 1.0}, torch::kFloat32).view({1, 1, 1, 2, 3});
  const auto points = torch::rand({1, 1, 1, 2, 4, 2});
  const auto terms =
      compute_loss(logits, points, {build_view_targets({}, kRange, 4, "e")}, {"e"}, LossOptions(), kRange);
  double cls = 0;
  for (const double x : {0.5, -1.0, 2.0, -3.0, 0.0, 1.0}) cls += focal(x, 0);
  CHECK(std::abs(terms.cls[0] - cls) <= 1e-6);
  CHECK(terms.pts[0] == 0.0);
  CHECK(terms.dir[0] == 0.0);
  CHECK(std::abs(terms.total.item<double>() - 3.0 * cls) <= 1e-5);
  CHECK(terms.num_gt == 0);
}

TEST_CASE("compute_loss over views and layers is the mean of the per-view losses", "[training][losses]") {
  torch::manual_seed(2);
  const std::vector<ViewTargets> targets = three_views();
  const int64_t L = 2, B = 3, S = 1, N = 4;
  const auto logits = torch::randn({L, B, S, N, 3});
  const auto points = torch::rand({L, B, S, N, 4, 2});
  const auto all = compute_loss(logits, points, targets, {"a", "b", "c"}, LossOptions(), kRange);
  double mean_total = 0;
  std::vector<double> cls(L, 0.0);
  for (int64_t v = 0; v < B; ++v) {
    const auto one =
        compute_loss(logits.narrow(1, v, 1), points.narrow(1, v, 1), {targets[v]}, {}, LossOptions(), kRange);
    mean_total += one.total.item<double>() / B;
    for (int64_t l = 0; l < L; ++l) cls[l] += one.cls[l] / B;
  }
  CHECK(std::abs(all.total.item<double>() - mean_total) <= 1e-5);
  for (int64_t l = 0; l < L; ++l) CHECK(std::abs(all.cls[l] - cls[l]) <= 1e-5);
  CHECK(all.num_gt == 3);
  // The logged terms reproduce the total.
  double from_logs = 0;
  for (int64_t l = 0; l < L; ++l) from_logs += (3.0 * all.cls[l] + 4.0 * all.pts[l] + 0.05 * all.dir[l]) / L;
  CHECK(std::abs(all.total.item<double>() - from_logs) <= 1e-5);
}

TEST_CASE("compute_loss with batch normalization divides by the batch's GT count (MapTR)", "[training][losses]") {
  torch::manual_seed(5);
  const std::vector<ViewTargets> targets = three_views();
  const int64_t L = 2, B = 3, S = 1, N = 4;
  const std::vector<int64_t> num_gt = {2, 0, 1};
  const auto logits = torch::randn({L, B, S, N, 3});
  const auto points = torch::rand({L, B, S, N, 4, 2});
  LossOptions batch;
  batch.normalization("batch");
  const auto all = compute_loss(logits, points, targets, {"a", "b", "c"}, batch, kRange);
  // A view alone with per_view normalisation is its sum over layers / (L n_v): undo the n_v, sum
  // the views and divide by the batch's 3 GT.
  double expected = 0;
  for (int64_t v = 0; v < B; ++v) {
    const auto one =
        compute_loss(logits.narrow(1, v, 1), points.narrow(1, v, 1), {targets[v]}, {}, LossOptions(), kRange);
    expected += one.total.item<double>() * static_cast<double>(std::max<int64_t>(1, num_gt[v])) / 3.0;
  }
  CHECK(std::abs(all.total.item<double>() - expected) <= 1e-5);
  double from_logs = 0;
  for (int64_t l = 0; l < L; ++l) from_logs += (3.0 * all.cls[l] + 4.0 * all.pts[l] + 0.05 * all.dir[l]) / L;
  CHECK(std::abs(all.total.item<double>() - from_logs) <= 1e-5);
  // Per view it is another number: the view without GT weighs 1/3 of its focal sum instead of all of it.
  const auto per_view = compute_loss(logits, points, targets, {"a", "b", "c"}, LossOptions(), kRange);
  CHECK(std::abs(per_view.total.item<double>() - all.total.item<double>()) > 1e-3);
}

TEST_CASE("compute_loss gradients are finite", "[training][losses]") {
  torch::manual_seed(3);
  std::vector<ViewTargets> targets;
  for (int64_t v = 0; v < 4; ++v) {
    std::vector<ViewElement> els;
    for (int64_t g = 0; g < v; ++g) {
      std::vector<std::pair<double, double>> pts;
      for (int64_t i = 0; i < 6; ++i) pts.emplace_back(0.1 + 0.15 * i, 0.2 + 0.1 * g);
      if (g == 2) {  // a closed ring
        pts[2].second += 0.3;
        pts.back() = pts.front();
      }
      els.push_back(element_uv(static_cast<int>(g), pts, g == 2));
    }
    targets.push_back(build_view_targets(els, kRange, 6, "v"));
  }
  auto logits = torch::randn({3, 2, 2, 10, 3}).requires_grad_();
  auto points = torch::rand({3, 2, 2, 10, 6, 2});
  points.index_put_({0, 0, 1, 0}, 0.5);  // a degenerate prediction: all points equal (zero segments)
  points.requires_grad_();
  const auto terms = compute_loss(logits, points, targets, {}, LossOptions(), kRange);
  terms.total.backward();
  CHECK(std::isfinite(terms.total.item<double>()));
  CHECK(torch::isfinite(logits.grad()).all().item<bool>());
  CHECK(torch::isfinite(points.grad()).all().item<bool>());
  CHECK(logits.grad().abs().sum().item<double>() > 0);
  CHECK(points.grad().abs().sum().item<double>() > 0);
  CHECK_THROWS_AS(compute_loss(logits, points, std::vector<ViewTargets>(targets.begin(), targets.begin() + 3), {},
                               LossOptions(), kRange),
                  flexmap::Error);
}

TEST_CASE("compute_loss at training size (L 3, 24 views, N 30, P 20, G 15)", "[training][losses]") {
  torch::manual_seed(4);
  const int64_t L = 3, V = 24, N = 30, P = 20;
  std::vector<ViewTargets> targets;
  for (int64_t v = 0; v < V; ++v) {
    std::vector<ViewElement> els;
    for (int64_t g = 0; g < 15; ++g) {
      const bool closed = g % 5 == 1;
      const auto uv = torch::rand({P, 2}, torch::kFloat64);
      std::vector<std::pair<double, double>> pts;
      for (int64_t i = 0; i < P; ++i) pts.emplace_back(uv[i][0].item<double>(), uv[i][1].item<double>());
      if (closed) pts.back() = pts.front();
      els.push_back(element_uv(static_cast<int>(g % 3), pts, closed));
    }
    targets.push_back(build_view_targets(els, kRange, P, "v" + std::to_string(v)));
  }
  const auto logits = torch::randn({L, 4, 6, N, 3}).requires_grad_();
  const auto points = torch::rand({L, 4, 6, N, P, 2}).requires_grad_();
  compute_loss(logits, points, targets, {}, LossOptions(), kRange);  // warm-up
  const auto t0 = std::chrono::steady_clock::now();
  const auto terms = compute_loss(logits, points, targets, {}, LossOptions(), kRange);
  const auto t1 = std::chrono::steady_clock::now();
  terms.total.backward();
  const auto t2 = std::chrono::steady_clock::now();
  using ms = std::chrono::duration<double, std::milli>;
  const double forward_ms = ms(t1 - t0).count(), backward_ms = ms(t2 - t1).count();
  WARN("compute_loss forward " << forward_ms << " ms, backward " << backward_ms << " ms");
  CHECK(terms.num_gt == V * 15);
  CHECK(std::isfinite(terms.total.item<double>()));
  CHECK(torch::isfinite(points.grad()).all().item<bool>());
}
