#include <cmath>
#include <map>
#include <set>

#include "flexmap/core/error.h"
#include "flexmap/data/batch_sampler.h"
#include "support/catch.h"

using namespace flexmap::data;

namespace {

SamplerSettings mixed(int64_t frames) {
  SamplerSettings o;
  o.camera_configs = {"front", "back", "front_back", "all6", "four"};
  o.num_frames = {1, 2, 3};
  o.frames_per_batch = frames;
  o.seed = 11;
  return o;
}

}  // namespace

TEST_CASE("dynamic batches: one (configuration, T) per step, fixed frame budget", "[data][sampler]") {
  const DynamicBatchSampler sampler(nuscenes_camera_configs(), mixed(12), SceneLayout::uniform(400, 40));
  std::set<std::pair<std::string, int64_t>> seen;
  for (int64_t step = 0; step < 300; ++step) {
    const auto p = sampler.plan(step);
    INFO("step " << step << ": " << p.camera_config << " T=" << p.num_frames);
    const int64_t s = p.frames_per_sequence();
    CHECK(s <= 12);
    CHECK(static_cast<int64_t>(p.samples.size()) == 12 / s);
    CHECK(p.cameras == nuscenes_camera_configs().at(p.camera_config));
    for (const auto i : p.samples) {
      CHECK(i >= 0);
      CHECK(i < 400);
      CHECK(i % 40 >= p.num_frames - 1);  // T-1 predecessors in the same scene
    }
    seen.insert({p.camera_config, p.num_frames});
  }
  // all6 with T = 3 needs 18 frames: never drawn; every other pair is.
  CHECK(seen.count({"all6", 3}) == 0);
  CHECK(seen.size() == sampler.choices().size());
  CHECK(sampler.choices().size() == 5 * 3 - 1);
}

TEST_CASE("dynamic batches are a pure function of (seed, step)", "[data][sampler]") {
  const DynamicBatchSampler a(nuscenes_camera_configs(), mixed(24), SceneLayout::uniform(400, 40));
  const DynamicBatchSampler b(nuscenes_camera_configs(), mixed(24), SceneLayout::uniform(400, 40));
  auto other = mixed(24);
  other.seed = 12;
  const DynamicBatchSampler c(nuscenes_camera_configs(), other, SceneLayout::uniform(400, 40));
  int64_t differ = 0;
  for (int64_t step : {0, 1, 7, 1000, 123456}) {
    CHECK(a.plan(step).samples == b.plan(step).samples);
    CHECK(a.plan(step).camera_config == b.plan(step).camera_config);
    differ += a.plan(step).samples != c.plan(step).samples;
  }
  CHECK(differ >= 4);
  CHECK(a.plan(5).samples != a.plan(6).samples);
}

TEST_CASE("dynamic batches: S = V x T spans 1..24 with 24 frames per batch", "[data][sampler]") {
  auto o = mixed(24);
  o.num_frames = {1, 2, 3, 4};
  const DynamicBatchSampler sampler(nuscenes_camera_configs(), o, SceneLayout::uniform(1000, 40));
  std::set<int64_t> sizes;
  for (const auto& c : sampler.choices()) sizes.insert(static_cast<int64_t>(c.cameras.size()) * c.num_frames);
  CHECK(*sizes.rbegin() == 24);
  CHECK(*sizes.begin() == 1);
}

TEST_CASE("dynamic batches: configuration errors name the key", "[data][sampler]") {
  auto o = mixed(12);
  o.camera_configs = {"front", "nope"};
  try {
    DynamicBatchSampler(nuscenes_camera_configs(), o, SceneLayout::uniform(100, 10));
    FAIL("no error");
  } catch (const flexmap::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains("train.camera_configs") && Catch::Contains("nope"));
  }
  o = mixed(4);
  o.camera_configs = {"all6"};
  CHECK_THROWS_AS(DynamicBatchSampler(nuscenes_camera_configs(), o, SceneLayout::uniform(100, 10)), flexmap::Error);
  CHECK_THROWS_AS(DynamicBatchSampler(nuscenes_camera_configs(), mixed(12), SceneLayout::uniform(0, 10)),
                  flexmap::Error);
}

TEST_CASE("dynamic batches: configurations are drawn in proportion to their weights", "[data][sampler]") {
  auto o = mixed(12);
  o.camera_configs = {"front", "back", "all6"};
  o.num_frames = {1, 2};  // every configuration fits T = 1 and T = 2 (all6: S = 12)
  o.config_weights = {{"back", 0.0}, {"all6", 2.0}};
  const DynamicBatchSampler sampler(nuscenes_camera_configs(), o, SceneLayout::uniform(400, 40));
  REQUIRE(sampler.choices().size() == 4);  // back (weight 0) has no pair
  std::map<std::pair<std::string, int64_t>, int64_t> count;
  const int64_t n = 6000;
  for (int64_t step = 0; step < n; ++step) {
    const auto p = sampler.plan(step);
    ++count[{p.camera_config, p.num_frames}];
  }
  CHECK(count.count({"back", 1}) == 0);
  CHECK(count.count({"back", 2}) == 0);
  // Pair weights 1, 1, 2, 2 (sum 6). A frequency's standard deviation at n = 6000 is <= 0.0061;
  // the tolerance is 4 of them.
  CHECK(static_cast<double>(count[{"front", 1}]) / n == Approx(1.0 / 6).margin(0.025));
  CHECK(static_cast<double>(count[{"front", 2}]) / n == Approx(1.0 / 6).margin(0.025));
  CHECK(static_cast<double>(count[{"all6", 1}]) / n == Approx(2.0 / 6).margin(0.025));
  CHECK(static_cast<double>(count[{"all6", 2}]) / n == Approx(2.0 / 6).margin(0.025));
}

TEST_CASE("dynamic batches: equal weights keep the unweighted plans, bad weights are errors", "[data][sampler]") {
  auto weighted = mixed(12);
  for (const auto& name : weighted.camera_configs) weighted.config_weights[name] = 2.5;
  const DynamicBatchSampler a(nuscenes_camera_configs(), mixed(12), SceneLayout::uniform(400, 40));
  const DynamicBatchSampler b(nuscenes_camera_configs(), weighted, SceneLayout::uniform(400, 40));
  for (int64_t step = 0; step < 50; ++step) {
    CHECK(a.plan(step).camera_config == b.plan(step).camera_config);
    CHECK(a.plan(step).num_frames == b.plan(step).num_frames);
    CHECK(a.plan(step).samples == b.plan(step).samples);
  }
  auto o = mixed(12);
  o.config_weights = {{"front3", 1.0}};
  CHECK_THROWS_WITH(DynamicBatchSampler(nuscenes_camera_configs(), o, SceneLayout::uniform(400, 40)),
                    Catch::Contains("train.camera_config_weights") && Catch::Contains("'front3' is not in"));
  o.config_weights = {{"back", -1.0}};
  CHECK_THROWS_WITH(DynamicBatchSampler(nuscenes_camera_configs(), o, SceneLayout::uniform(400, 40)),
                    Catch::Contains("train.camera_config_weights") && Catch::Contains("'back'"));
  for (const auto& name : o.camera_configs) o.config_weights[name] = 0.0;
  CHECK_THROWS_WITH(DynamicBatchSampler(nuscenes_camera_configs(), o, SceneLayout::uniform(400, 40)),
                    Catch::Contains("weight > 0"));
}

TEST_CASE("dynamic batches: the paper's S in 2..24 (min_frames 2) and the distribution of S", "[data][sampler]") {
  SamplerSettings o;
  o.camera_configs = {"front", "back", "front_back", "all6", "front3", "back3", "sides", "four"};
  o.num_frames = {1, 2, 3, 4};
  o.frames_per_batch = 48;
  o.min_frames_per_sequence = 2;
  const DynamicBatchSampler sampler(nuscenes_camera_configs(), o, SceneLayout::uniform(400, 40));
  // 8 configurations x 4 T = 32 pairs, less front and back with T = 1.
  CHECK(sampler.choices().size() == 30);
  const auto dist = sampler.frames_per_sequence_distribution();
  // V = 1: T 2..4; V = 2: 2, 4, 6, 8; V = 3 (x2): 3, 6, 9, 12; V = 4 (x2): 4, 8, 12, 16; V = 6: 6 .. 24.
  const std::map<int64_t, int> pairs = {{2, 3}, {3, 4},  {4, 5},  {6, 4},  {8, 3},
                                        {9, 2}, {12, 5}, {16, 2}, {18, 1}, {24, 1}};
  REQUIRE(dist.size() == pairs.size());
  for (const auto& [s, n] : pairs) {
    INFO("S = " << s);
    CHECK(dist.at(s) == Approx(n / 30.0).epsilon(1e-12));
  }
  std::map<int64_t, int> drawn;
  const int steps = 30000;
  for (int64_t step = 0; step < steps; ++step) {
    const auto p = sampler.plan(step);
    ++drawn[p.frames_per_sequence()];
    CHECK(p.frames_per_sequence() >= 2);
  }
  for (const auto& [s, n] : pairs) {
    INFO("S = " << s);  // binomial: sd <= sqrt(30000 * 0.25) = 87 draws
    CHECK(std::abs(drawn[s] - steps * n / 30.0) <= 4 * std::sqrt(steps * (n / 30.0) * (1 - n / 30.0)));
  }
  o.min_frames_per_sequence = 25;
  CHECK_THROWS_WITH(DynamicBatchSampler(nuscenes_camera_configs(), o, SceneLayout::uniform(400, 40)),
                    Catch::Contains("train.min_frames"));
}
