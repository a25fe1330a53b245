#include <random>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/evaluator.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"

using namespace flexmap;
using namespace flexmap::evaluation;
using namespace flexmap::testing;

namespace {

const std::vector<double> kRange = {-30, -30, 30, 30};

EvalOptions options(int64_t threads = 1) {
  EvalOptions o;
  o.num_threads(threads);
  o.miou("off");
  return o;
}

// One stream "F", one sample per frame list entry.
EvalResult run(const std::vector<ResultFrame>& gt, const std::vector<ResultFrame>& pred,
               const std::vector<NamedConfig>& configs = {{"front", {"F"}}}, int64_t threads = 1) {
  return evaluate(file(gt, "gt.json"), file(pred, "pred.json"), configs, options(threads), kRange);
}

const geometry::Polyline kA = segment(-10, 5, 10, 5);
const geometry::Polyline kB = segment(0, -20, 0, 20);
const geometry::Polyline kC = segment(-20, -10, 20, -12);

}  // namespace

TEST_CASE("perfect predictions give AP 1 at every threshold", "[evaluation][evaluator]") {
  const auto r = run({frame("s0", "F", {element(0, kA), element(1, kB), element(2, kC)})},
                     {frame("s0", "F", {element(0, kA, 0.9), element(1, kB, 0.8), element(2, kC, 0.7)})});
  const ConfigMetrics& m = r.configs.at(0);
  for (int c = 0; c < 3; ++c) {
    for (int t = 0; t < 3; ++t) CHECK(*m.overall[c].ap[t] == Approx(1.0));
    CHECK(m.overall[c].num_gt == 1);
    CHECK(m.overall[c].num_dets == 1);
  }
  CHECK(*m.map == Approx(1.0));
}

TEST_CASE("a prediction shifted by 0.7 m is TP only at 1.0 and 1.5 m", "[evaluation][evaluator]") {
  const auto r = run({frame("s0", "F", {element(0, kA)})}, {frame("s0", "F", {element(0, shifted(kA, 0, 0.7), 0.9)})});
  const ClassMetrics& c = r.configs[0].overall[0];
  CHECK(*c.ap[0] == 0.0);
  CHECK(*c.ap[1] == Approx(1.0));
  CHECK(*c.ap[2] == Approx(1.0));
  CHECK(*c.recall[0] == 0.0);
  // Classes without GT are left out of mAP: only the divider counts.
  CHECK_FALSE(r.configs[0].overall[1].ap[0].has_value());
  CHECK(*r.configs[0].map == Approx(2.0 / 3.0));
}

TEST_CASE("a duplicate prediction is a false positive and the higher score wins", "[evaluation][evaluator]") {
  const MatchSettings s;
  // The 0.9 duplicate is 0.3 m off, the exact one has 0.8: greedy by score makes the worse one the TP.
  const FrameMatch f = match_frame({element(0, kA, 0.8), element(0, shifted(kA, 0.3, 0), 0.9)}, {element(0, kA)}, s);
  CHECK(f.dets[1].tp_mask == 0b111u);
  CHECK(f.dets[0].tp_mask == 0u);
  const auto r = run({frame("s0", "F", {element(0, kA)})},
                     {frame("s0", "F", {element(0, kA, 0.8), element(0, shifted(kA, 0.3, 0), 0.9)})});
  CHECK(*r.configs[0].overall[0].ap[0] == Approx(1.0));  // the FP comes after recall 1
  CHECK(r.configs[0].overall[0].num_dets == 2);
}

TEST_CASE("the nearest GT is taken even when it is already matched (MapTR)", "[evaluation][evaluator]") {
  const MatchSettings s;
  const auto g1 = segment(-10, 0, 10, 0), g2 = segment(-10, 1.0, 10, 1.0);
  // p2 is 0.2 m from g1 (taken by p1) and 0.8 m from g2: it stays an FP at 1.0 m.
  const FrameMatch f =
      match_frame({element(0, g1, 0.9), element(0, shifted(g1, 0, 0.2), 0.8)}, {element(0, g1), element(0, g2)}, s);
  CHECK(f.dets[0].tp_mask == 0b111u);
  CHECK(f.dets[1].tp_mask == 0u);
}

TEST_CASE("predictions in a frame without GT are all false positives", "[evaluation][evaluator]") {
  const auto r =
      run({frame("s0", "F", {element(0, kA)}), frame("s1", "F", {})},
          {frame("s0", "F", {element(0, kA, 0.5)}), frame("s1", "F", {element(0, kA, 0.9), element(0, kB, 0.8)})});
  const ClassMetrics& c = r.configs[0].overall[0];
  // Order: FP (0.9), FP (0.8), TP (0.5): precision 1/3 at recall 1.
  for (int t = 0; t < 3; ++t) CHECK(*c.ap[t] == Approx(1.0 / 3.0));
  CHECK(c.num_dets == 3);
  CHECK(c.num_gt == 1);
}

TEST_CASE("AP is per stream and averaged over the streams with GT", "[evaluation][evaluator]") {
  // Stream F: perfect (AP 1). Stream B: one FP above the TP (AP 0.5). Boundary GT only in F.
  const std::vector<ResultFrame> gt = {frame("s0", "F", {element(0, kA), element(2, kC)}),
                                       frame("s0", "B", {element(0, kA)})};
  const std::vector<ResultFrame> pred = {
      frame("s0", "F", {element(0, kA, 0.9), element(2, kC, 0.9)}),
      frame("s0", "B", {element(0, kB, 0.9), element(0, kA, 0.5), element(2, kC, 0.7)})};
  const auto r = run(gt, pred, {{"front_back", {"F", "B"}}, {"front", {"F"}}});
  const ConfigMetrics& fb = r.configs[0];
  CHECK(*fb.per_view.at("F")[0].ap[0] == Approx(1.0));
  CHECK(*fb.per_view.at("B")[0].ap[0] == Approx(0.5));
  CHECK(*fb.overall[0].ap[0] == Approx(0.75));
  CHECK(*fb.overall[2].ap[1] == Approx(1.0));  // B has no boundary GT: left out of the average
  CHECK_FALSE(fb.per_view.at("B")[2].ap[1].has_value());
  CHECK(fb.overall[2].num_dets == 2);
  CHECK(*fb.map == Approx((0.75 + 1.0) / 2));
  CHECK(*r.configs[1].map == Approx(1.0));
  CHECK(r.configs[1].num_samples == 1);
}

TEST_CASE("prepare_points resamples, clamps to bev_range and rejects zero-length GT", "[evaluation][evaluator]") {
  MatchSettings s;
  s.num_points = 5;
  int64_t clamped = 0;
  const auto p = prepare_points(segment(20, 0, 40, 0, 2), s, false, &clamped, "t");
  REQUIRE(p.size() == 5);
  CHECK(p[1].x() == Approx(25.0));
  CHECK(p[4].x() == Approx(30.0));  // 40 clamped onto x_max
  CHECK(clamped == 2);              // 35 and 40 move onto 30
  const auto dot = prepare_points({{1, 1}, {1, 1}}, s, false, nullptr, "t");
  CHECK(dot.size() == 5);
  CHECK_THROWS_WITH(prepare_points({{1, 1}, {1, 1}}, s, true, nullptr, "gt 3"),
                    Catch::Contains("gt 3") && Catch::Contains("zero length"));
}

TEST_CASE("bad pairings and metadata give clear errors", "[evaluation][evaluator]") {
  const std::vector<ResultFrame> gt = {frame("s0", "F", {element(0, kA)}), frame("s1", "F", {})};
  CHECK_THROWS_WITH(run(gt, {frame("s0", "F", {})}),
                    Catch::Contains("1 ground-truth frame(s)") && Catch::Contains("s1/F"));
  CHECK_THROWS_WITH(run(gt, {frame("s0", "F", {}), frame("s1", "F", {}), frame("s9", "F", {})}),
                    Catch::Contains("no ground-truth frame (first: s9/F)"));
  CHECK_THROWS_WITH(run(gt, {frame("s0", "F", {}), frame("s1", "F", {})}, {{"front_back", {"F", "B"}}}),
                    Catch::Contains("no frame of stream B"));
  const std::vector<ResultFrame> partial = {frame("s0", "F", {}), frame("s0", "B", {}), frame("s1", "F", {})};
  CHECK_THROWS_WITH(run(partial, partial, {{"front_back", {"F", "B"}}}),
                    Catch::Contains("sample s1 has no ground-truth frame of stream B"));
  ResultFile p = file({frame("s0", "F", {}), frame("s1", "F", {})}, "pred.json");
  p.meta.classes = {"divider"};
  CHECK_THROWS_WITH(evaluate(file(gt, "gt.json"), p, {{"front", {"F"}}}, options(), kRange),
                    Catch::Contains("pred.json: meta.classes"));
  p.meta.classes = ResultMeta{}.classes;
  p.meta.bev_range = {-15, -30, 15, 30};
  CHECK_THROWS_WITH(evaluate(file(gt, "gt.json"), p, {{"front", {"F"}}}, options(), kRange),
                    Catch::Contains("bev_range"));
}

TEST_CASE("mIoU 'auto' without camera metadata is skipped with a note and 'on' is an error",
          "[evaluation][evaluator]") {
  EvalOptions o = options();
  o.miou("auto");
  const auto gt = file({frame("s0", "F", {element(0, kA)})}, "gt.json");
  const auto pr = file({frame("s0", "F", {element(0, kA, 0.9)})}, "pred.json");
  const auto r = evaluate(gt, pr, {{"front", {"F"}}}, o, kRange);
  CHECK_FALSE(r.configs[0].miou.has_value());
  CHECK_THAT(r.configs[0].miou_note, Catch::Contains("s0/F has no \"camera\""));
  o.miou("on");
  CHECK_THROWS_WITH(evaluate(gt, pr, {{"front", {"F"}}}, o, kRange), Catch::Contains("\"camera\""));
}

TEST_CASE("one and two threads give the same metrics", "[evaluation][evaluator]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-25, 25), n(-1, 1), sc(0, 1);
  std::vector<ResultFrame> gt, pred;
  for (int i = 0; i < 300; ++i) {
    ResultFrame g = frame("s" + std::to_string(i), "F", {}), p = frame("s" + std::to_string(i), "F", {});
    for (int k = 0; k < 6; ++k) {
      const auto line = segment(u(rng), u(rng), u(rng), u(rng), 20);
      g.elements.push_back(element(k % 3, line));
      p.elements.push_back(element(k % 3, shifted(line, n(rng), n(rng)), sc(rng)));
      p.elements.push_back(element(k % 3, segment(u(rng), u(rng), u(rng), u(rng), 20), sc(rng)));
    }
    gt.push_back(std::move(g));
    pred.push_back(std::move(p));
  }
  const auto a = run(gt, pred, {{"front", {"F"}}}, 1);
  const auto b = run(gt, pred, {{"front", {"F"}}}, 2);
  for (int c = 0; c < 3; ++c) {
    for (int t = 0; t < 3; ++t) CHECK(*a.configs[0].overall[c].ap[t] == *b.configs[0].overall[c].ap[t]);
  }
  CHECK(*a.configs[0].map > 0.05);
  CHECK(*a.configs[0].map < 0.95);
}
