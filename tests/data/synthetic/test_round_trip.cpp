// World -> images -> GT: the view-frame targets of the GT pipeline, projected back through the
// camera, land on the painted pixels of the rendered images.
#include <cmath>

#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "flexmap/geometry/view_frame.h"
#include "support/catch.h"
#include "support/synthetic_test_support.h"

using namespace flexmap::data;
using namespace flexmap::data::synthetic;
using flexmap::geometry::ViewElement;

namespace {

// Projects view-frame ground points into one view's image.
struct Projector {
  const flexmap::data::CameraView& view;
  Eigen::Matrix2d view_to_ego;
  flexmap::geometry::Rigid3 ego_to_cam;
  explicit Projector(const flexmap::data::CameraView& v)
      : view(v),
        view_to_ego(flexmap::geometry::ego_to_view(v.camera).transpose()),
        ego_to_cam(v.camera.cam_to_ego.inverse()) {}

  // Ground distance (m) from the camera to a view-frame point.
  double distance(const Eigen::Vector2d& p) const {
    return (view_to_ego * p - view.camera.center_ego().head<2>()).norm();
  }
  // Brightness R+G+B of the pixel under a view-frame ground point, or -1 when outside the image.
  double brightness(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d e = view_to_ego * p;
    const auto uv =
        flexmap::geometry::project(view.camera.intrinsics, ego_to_cam.apply(Eigen::Vector3d(e.x(), e.y(), 0)), 0.5);
    if (!uv) return -1;
    const int u = static_cast<int>(std::floor((*uv)(0))), v = static_cast<int>(std::floor((*uv)(1)));
    if (u < 1 || v < 1 || u >= view.image.cols - 1 || v >= view.image.rows - 1) return -1;
    const auto c = view.image.at<cv::Vec3b>(v, u);
    return c[0] + c[1] + c[2];
  }
  // Max brightness on the segment a-b (9 samples), -1 when any sample is outside the image.
  double max_brightness(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    double best = -1;
    for (int k = 0; k <= 8; ++k) {
      const double v = brightness(a + (b - a) * (k / 8.0));
      if (v < 0) return -1;
      best = std::max(best, v);
    }
    return best;
  }
};

Eigen::Vector2d left_normal(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d t = (b - a).normalized();
  return {-t.y(), t.x()};
}

struct Rate {
  int pass = 0, total = 0;
  void add(bool ok) {
    pass += ok;
    ++total;
  }
  double rate() const { return total ? static_cast<double>(pass) / total : 0.0; }
};

DataOptions clean_options() {
  DataOptions o;
  o.image_size({294, 518});
  o.synthetic().seed(21).num_train_samples(24).frames_per_scene(3);
  // All dividers solid (>= 2 lanes per direction: the centre line is never dashed), no photometric
  // change, no noise, no wear: any pixel difference is geometry.
  o.synthetic().world().min_lanes(2).dashed_probability(0.0).intersection_probability(0.7);
  o.synthetic().photometric().brightness(0).contrast(0).color_temperature(0).noise_std(0).paint_wear(0);
  o.synthetic().height_jitter(0.05).pitch_jitter_deg(1.0);
  return o;
}

}  // namespace

TEST_CASE("projected GT lands on painted dividers and kerbs and zebras", "[data][synthetic]") {
  const SyntheticDataset ds(clean_options(), Split::kTrain);
  Rate divider, divider_control, boundary, boundary_control;
  int zebras = 0, zebra_ok = 0;
  for (int64_t index = 0; index < ds.size(); index += 3) {
    const auto sample = ds.sample(index);
    for (const auto& view : sample.views) {
      const Projector proj(view);
      for (const ViewElement& e : view.gt) {
        if (e.cls == flexmap::geometry::kPedCrossing) {
          // Interior points of the ring (0.4 m from its edges) within 4-18 m: a zebra is bimodal.
          const auto& r = e.points;
          Eigen::Vector2d lo = r[0], hi = r[0];
          for (const auto& p : r) {
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
          }
          std::vector<double> values;
          for (double x = lo.x(); x <= hi.x(); x += 0.2) {
            for (double y = lo.y(); y <= hi.y(); y += 0.2) {
              const Eigen::Vector2d p(x, y);
              bool deep = flexmap::testing::inside_ring(p, r);
              for (const Eigen::Vector2d& d : {Eigen::Vector2d(0.4, 0), Eigen::Vector2d(-0.4, 0),
                                               Eigen::Vector2d(0, 0.4), Eigen::Vector2d(0, -0.4)}) {
                deep = deep && flexmap::testing::inside_ring(p + d, r);
              }
              if (!deep || proj.distance(p) < 4 || proj.distance(p) > 18) continue;
              const double b = proj.brightness(p);
              if (b >= 0) values.push_back(b);
            }
          }
          if (values.size() < 40) continue;
          const auto [mn, mx] = std::minmax_element(values.begin(), values.end());
          const double mid = (*mn + *mx) / 2;
          const double bright = std::count_if(values.begin(), values.end(), [&](double v) { return v > mid; }) /
                                static_cast<double>(values.size());
          ++zebras;
          zebra_ok += (*mx - *mn > 150 && bright > 0.2 && bright < 0.8) ? 1 : 0;
          continue;
        }
        for (size_t i = 0; i + 1 < e.points.size(); ++i) {
          const Eigen::Vector2d a = e.points[i], b = e.points[i + 1];
          if ((b - a).norm() < 1e-6) continue;
          const Eigen::Vector2d p = 0.5 * (a + b), n = left_normal(a, b);
          if (proj.distance(p) < 4 || proj.distance(p) > 20) continue;
          if (e.cls == flexmap::geometry::kDivider) {
            // Paint within +-0.3 m of the line, brighter than the lane 1.2 m beside it.
            const double on = proj.max_brightness(p - 0.3 * n, p + 0.3 * n), ref = proj.brightness(p + 1.2 * n);
            const double off = proj.max_brightness(p + 0.9 * n, p + 1.5 * n), ref2 = proj.brightness(p + 1.8 * n);
            if (on < 0 || ref < 0 || off < 0 || ref2 < 0) continue;
            divider.add(on > ref + 80);
            divider_control.add(off > ref2 + 80);
          } else {
            // Road on the right of a boundary (clockwise exteriors): kerb just left, asphalt right.
            const double kerb = proj.brightness(p + 0.1 * n), road = proj.brightness(p - 0.8 * n);
            const double road2 = proj.brightness(p - 1.5 * n);
            if (kerb < 0 || road < 0 || road2 < 0) continue;
            boundary.add(kerb > road + 40);
            boundary_control.add(road2 > road + 40);
          }
        }
      }
    }
  }
  INFO("divider " << divider.pass << "/" << divider.total << ", control " << divider_control.pass << "/"
                  << divider_control.total << "; boundary " << boundary.pass << "/" << boundary.total << ", control "
                  << boundary_control.pass << "/" << boundary_control.total << "; zebras " << zebra_ok << "/"
                  << zebras);
  REQUIRE(divider.total >= 200);
  REQUIRE(boundary.total >= 100);
  CHECK(divider.rate() >= 0.9);
  CHECK(divider_control.rate() <= 0.15);
  CHECK(boundary.rate() >= 0.8);
  CHECK(boundary_control.rate() <= 0.2);
  REQUIRE(zebras >= 3);
  CHECK(zebra_ok >= 0.8 * zebras);
}
