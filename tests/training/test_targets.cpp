#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/training/targets.h"
#include "support/catch.h"

using flexmap::geometry::ViewElement;
using namespace flexmap::training;

namespace {

const std::vector<double> kRange = {-30, -30, 30, 30};

ViewElement element(int cls, std::vector<std::pair<double, double>> pts, bool closed) {
  ViewElement e;
  e.cls = cls;
  e.closed = closed;
  for (const auto& [x, y] : pts) e.points.emplace_back(x, y);
  return e;
}

double max_diff(const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<double>(); }

// [P, 2] normalised points of (x, y) metres over kRange.
torch::Tensor normalised(const std::vector<std::pair<double, double>>& pts) {
  auto t = torch::empty({static_cast<int64_t>(pts.size()), 2});
  for (size_t i = 0; i < pts.size(); ++i) {
    t[i][0] = (pts[i].first + 30) / 60;
    t[i][1] = (pts[i].second + 30) / 60;
  }
  return t;
}

}  // namespace

TEST_CASE("build_view_targets: open polyline has forward and reversed orderings", "[training][targets]") {
  const std::vector<std::pair<double, double>> pts = {{-30, 0}, {0, 6}, {12, 30}};
  const auto t = build_view_targets({element(2, pts, false)}, kRange, 3, "tok/CAM_FRONT");
  REQUIRE(t.labels.sizes() == torch::IntArrayRef({1}));
  REQUIRE(t.orderings.sizes() == torch::IntArrayRef({1, 2, 3, 2}));
  CHECK(t.labels[0].item<int64_t>() == 2);
  CHECK(t.valid.all().item<bool>());
  const auto fwd = normalised(pts);
  CHECK(max_diff(t.orderings[0][0], fwd) <= 1e-7);
  CHECK(max_diff(t.orderings[0][1], fwd.flip(0)) <= 1e-7);
  CHECK(std::abs(t.orderings[0][0][0][0].item<double>()) <= 1e-12);  // x = x_min -> u = 0
  CHECK(std::abs(t.orderings[0][0][2][1].item<double>() - 1.0) <= 1e-12);
  CHECK(max_diff(t.points_m[0], torch::tensor({-30.0, 0.0, 0.0, 6.0, 12.0, 30.0}).view({3, 2})) <= 1e-6);
}

TEST_CASE("build_view_targets: a closed ring gives every cyclic shift in both directions", "[training][targets]") {
  // P = 5: four distinct vertices d0..d3 and d0 repeated last.
  const std::vector<std::pair<double, double>> ring = {{0, 0}, {6, 0}, {6, 6}, {0, 6}, {0, 0}};
  const std::vector<std::pair<double, double>> line = {{-6, -6}, {-3, -3}, {0, 0}, {3, 3}, {6, 6}};
  const auto t = build_view_targets({element(0, line, false), element(1, ring, true)}, kRange, 5, "ctx");
  const int64_t K = 4;
  REQUIRE(t.orderings.sizes() == torch::IntArrayRef({2, 2 * K, 5, 2}));
  // The open element: 2 valid orderings, the padded ones repeat ordering 0 and are invalid.
  CHECK(t.valid[0].sum().item<int64_t>() == 2);
  CHECK(t.valid[0][0].item<bool>());
  CHECK(t.valid[0][1].item<bool>());
  for (int64_t o = 2; o < 2 * K; ++o) CHECK(max_diff(t.orderings[0][o], t.orderings[0][0]) == 0.0);
  // The ring: all 8 valid, each a closed ring, shift k = distinct vertices rolled right by k.
  CHECK(t.valid[1].all().item<bool>());
  const auto d = normalised(ring).narrow(0, 0, K);  // [K, 2]
  for (int64_t k = 0; k < K; ++k) {
    const auto fwd = torch::cat({d.roll(k, 0), d.roll(k, 0).narrow(0, 0, 1)});
    const auto rev = torch::cat({d.flip(0).roll(k, 0), d.flip(0).roll(k, 0).narrow(0, 0, 1)});
    CHECK(max_diff(t.orderings[1][k], fwd) <= 1e-7);
    CHECK(max_diff(t.orderings[1][K + k], rev) <= 1e-7);
  }
  CHECK(max_diff(t.orderings[1][0], normalised(ring)) <= 1e-7);  // ordering 0 is the input
  for (int64_t o = 0; o < 2 * K; ++o) CHECK(max_diff(t.orderings[1][o][0], t.orderings[1][o][4]) == 0.0);
  // All 8 orderings differ from each other.
  int64_t equal_pairs = 0;
  for (int64_t a = 0; a < 2 * K; ++a)
    for (int64_t b = a + 1; b < 2 * K; ++b) equal_pairs += max_diff(t.orderings[1][a], t.orderings[1][b]) == 0.0;
  CHECK(equal_pairs == 0);
}

TEST_CASE("build_view_targets: empty view gives G = 0 with the trailing dims", "[training][targets]") {
  const auto t = build_view_targets({}, kRange, 20, "ctx");
  CHECK(t.labels.sizes() == torch::IntArrayRef({0}));
  CHECK(t.orderings.sizes() == torch::IntArrayRef({0, 2, 20, 2}));
  CHECK(t.valid.sizes() == torch::IntArrayRef({0, 2}));
  CHECK(t.points_m.sizes() == torch::IntArrayRef({0, 20, 2}));
  CHECK(t.labels.scalar_type() == torch::kInt64);
  CHECK(t.valid.scalar_type() == torch::kBool);
}

TEST_CASE("build_view_targets: errors name the context", "[training][targets]") {
  const auto ok = element(0, {{0, 0}, {1, 1}, {2, 2}}, false);
  SECTION("wrong point count") {
    CHECK_THROWS_WITH(build_view_targets({ok}, kRange, 4, "tok1/CAM_BACK"),
                      Catch::Contains("tok1/CAM_BACK") && Catch::Contains("3 points, expected 4"));
  }
  SECTION("outside bev_range") {
    const auto far = element(0, {{0, 0}, {1, 1}, {30.01, 2}}, false);
    CHECK_THROWS_WITH(build_view_targets({ok, far}, kRange, 3, "tok2/CAM_FRONT"),
                      Catch::Contains("tok2/CAM_FRONT") && Catch::Contains("outside bev_range"));
  }
  SECTION("non-finite point") {
    const auto nan = element(0, {{0, 0}, {std::nan(""), 1}, {2, 2}}, false);
    CHECK_THROWS_AS(build_view_targets({nan}, kRange, 3, "ctx"), flexmap::Error);
  }
  SECTION("closed without the repeated first point") {
    const auto ring = element(1, {{0, 0}, {1, 0}, {1, 1}, {0, 1}}, true);
    CHECK_THROWS_WITH(build_view_targets({ring}, kRange, 4, "tok3"), Catch::Contains("tok3"));
  }
  SECTION("bad bev_range") { CHECK_THROWS_AS(build_view_targets({ok}, {0, 0, 0, 1}, 3, "ctx"), flexmap::Error); }
}

TEST_CASE("build_view_targets: points on the range edge within epsilon are clamped", "[training][targets]") {
  const auto e = element(0, {{-30 - 1e-6, 0}, {0, 0}, {30 + 1e-6, 30}}, false);
  const auto t = build_view_targets({e}, kRange, 3, "ctx");
  CHECK(t.orderings.min().item<double>() == 0.0);
  CHECK(t.orderings.max().item<double>() == 1.0);
}

TEST_CASE("batch_targets pads GT and orderings", "[training][targets]") {
  const auto a = build_view_targets({element(0, {{0, 0}, {1, 1}, {2, 2}, {3, 3}}, false)}, kRange, 4, "a");
  const auto b = build_view_targets(
      {element(2, {{0, 0}, {1, 0}, {2, 0}, {3, 0}}, false), element(1, {{0, 0}, {6, 0}, {0, 6}, {0, 0}}, true)}, kRange,
      4, "b");
  const auto empty = build_view_targets({}, kRange, 4, "c");
  const auto bt = batch_targets({a, b, empty}, 4, torch::kCPU);
  REQUIRE(bt.orderings.sizes() == torch::IntArrayRef({3, 2, 6, 4, 2}));
  CHECK(bt.num_gt == std::vector<int64_t>{1, 2, 0});
  CHECK(bt.valid.sum().item<int64_t>() == 2 + (2 + 6));
  CHECK(bt.valid[0][1].any().item<bool>() == false);
  CHECK(bt.valid[2].any().item<bool>() == false);
  CHECK(bt.labels[1][1].item<int64_t>() == 1);
  CHECK(max_diff(bt.orderings[1][1], b.orderings[1]) == 0.0);
  CHECK(max_diff(bt.orderings[0][0].narrow(0, 0, 2), a.orderings[0]) == 0.0);
  // Rings gathered on their own: view 1 has one (GT 1); padding points at column G = 2.
  REQUIRE(bt.ring_index.sizes() == torch::IntArrayRef({3, 1}));
  CHECK(bt.ring_index[0][0].item<int64_t>() == 2);
  CHECK(bt.ring_index[1][0].item<int64_t>() == 1);
  CHECK(bt.ring_index[2][0].item<int64_t>() == 2);
  CHECK(max_diff(bt.ring_orderings[1][0], bt.orderings[1][1]) == 0.0);
  CHECK(bt.ring_valid[1][0].sum().item<int64_t>() == 6);
  CHECK(bt.ring_valid[0].any().item<bool>() == false);
  CHECK_THROWS_WITH(batch_targets({a, b}, 5, torch::kCPU, {"tokA", "tokB"}), Catch::Contains("tokA"));
}
