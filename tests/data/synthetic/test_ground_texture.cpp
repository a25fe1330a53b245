#include "flexmap/data/synthetic/ground_texture.h"
#include "support/catch.h"

using namespace flexmap::data::synthetic;

namespace {

// A straight east-west road, 2 lanes per direction, 3.5 m lanes, a solid white lane divider at
// y = 3.5 and a zebra crossing at x = 20.
RoadNetwork straight_network() {
  RoadNetwork net;
  Road road;
  for (int i = 0; i <= 200; ++i) {
    road.center.emplace_back(-100.0 + i, 0.0);
    road.s.push_back(i);
  }
  road.lanes_left = road.lanes_right = 2;
  road.lane_width = 3.5;
  net.roads.push_back(road);
  RoadSurface surface;
  surface.polygon.exterior = {{-100, -7}, {100, -7}, {100, 7}, {-100, 7}, {-100, -7}};
  net.surfaces.push_back(surface);
  Divider d;
  d.line = {{-100, 3.5}, {100, 3.5}};
  d.width = 0.2;
  net.dividers.push_back(d);
  Crossing c;
  c.center = {20, 0};
  c.half_along = 2;
  c.half_across = 7;
  c.stripe = 0.5;
  c.stripe_gap = 0.5;
  net.crossings.push_back(c);
  return net;
}

SceneLook flat_look() {
  SceneLook look;
  look.asphalt = {80, 80, 80};
  look.sidewalk = {160, 150, 140};
  look.kerb = {210, 210, 210};
  look.terrain = {70, 120, 50};
  look.white = {240, 240, 240};
  look.yellow = {230, 180, 40};
  look.fine_noise = 0;
  look.coarse_noise = 0;
  look.kerb_width = 0.3;
  look.sidewalk_width = 3.0;
  return look;
}

void check_color(const cv::Vec3f& got, const cv::Vec3f& want, double tol) {
  for (int k = 0; k < 3; ++k) CHECK(got[k] == Approx(want[k]).margin(tol));
}

}  // namespace

TEST_CASE("the ground texture paints asphalt paint zebras kerbs sidewalks and terrain", "[data][synthetic]") {
  const auto net = straight_network();
  const auto look = flat_look();
  const GroundTexture g(net, look, {0, 0}, 40.0, 0.05);
  CHECK(g.num_levels() >= 5);
  // Colours at full resolution, tolerance 3 of 255 (anti-aliased edges are avoided).
  check_color(g.sample(0, 1.75, 0), look.asphalt, 3);  // lane centre
  check_color(g.sample(5, 3.5, 0), look.white, 3);     // on the divider
  check_color(g.sample(5, 7.15, 0), look.kerb, 3);     // kerb band, 0.15 m beyond the edge
  check_color(g.sample(5, 8.8, 0), look.sidewalk, 3);  // sidewalk
  check_color(g.sample(5, 15.0, 0), look.terrain, 3);  // beyond the sidewalk
  // The zebra: stripes from 0.3 m inside the kerb, 0.5 m wide, every 1.0 m across the road.
  check_color(g.sample(20, -7 + 0.3 + 0.25, 0), look.white, 3);
  check_color(g.sample(20, -7 + 0.3 + 0.75, 0), look.asphalt, 3);
  check_color(g.sample(23, -7 + 0.3 + 0.25, 0), look.asphalt, 3);  // beyond the crossing's depth
  // A coarse level averages the zebra: between asphalt and white.
  const cv::Vec3f avg = g.sample(20, -3.0, 4.0f);
  CHECK(avg[0] > look.asphalt[0] + 30);
  CHECK(avg[0] < look.white[0] - 30);
}

TEST_CASE("ground texture noise is tied to the global texel grid", "[data][synthetic]") {
  const auto net = straight_network();
  auto look = flat_look();
  look.fine_noise = 0.1;
  look.coarse_noise = 0.1;
  look.noise_key = 99;
  // Two textures centred 3.3 m apart (as for two frames) agree on the ground they share.
  const GroundTexture a(net, look, {0, 0}, 30.0, 0.05), b(net, look, {3.3, -1.1}, 30.0, 0.05);
  double max_diff = 0;
  for (double x = -5; x <= 5; x += 0.37) {
    for (double y = -5; y <= 5; y += 0.41) {
      const auto ca = a.sample(x, y, 0), cb = b.sample(x, y, 0);
      for (int k = 0; k < 3; ++k) max_diff = std::max(max_diff, std::abs(double(ca[k] - cb[k])));
    }
  }
  CHECK(max_diff < 1.0);
  // ... and the noise is there: the asphalt is not flat.
  double lo = 255, hi = 0;
  for (double x = 1; x < 2; x += 0.05) {
    const double v = a.sample(x, 1.75, 0)[0];
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  CHECK(hi - lo > 4.0);
}
