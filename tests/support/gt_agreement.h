#pragma once
// A dataset reader against the synthetic generator it was written from: the same camera, image
// differences, and how far the GT of one side lies from the other's, per class.
#include <algorithm>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "flexmap/data/dataset.h"
#include "flexmap/geometry/gt_pipeline.h"
#include "support/catch.h"
#include "support/nuscenes_test_support.h"

namespace flexmap::testing {

// Distances from the points of class-`cls` elements of `a` to the class-`cls` elements of `b`.
struct Agreement {
  int64_t points = 0, over = 0;  // points compared, points farther than the tolerance
  double worst = 0;
};
inline void class_distance(const std::vector<geometry::ViewElement>& a, const std::vector<geometry::ViewElement>& b,
                           int cls, double tol, Agreement& out) {
  for (const auto& e : a) {
    if (e.cls != cls) continue;
    for (const auto& p : e.points) {
      double best = 1e9;
      for (const auto& f : b) {
        if (f.cls == cls) best = std::min(best, directed_distance({p}, f.points));
      }
      out.points += 1;
      out.over += best > tol ? 1 : 0;
      out.worst = std::max(out.worst, best);
    }
  }
}

// The reader's camera is the generator's: intrinsics and camera -> ego to 1e-9.
inline void check_same_camera(const data::CameraView& r, const data::CameraView& g) {
  CHECK(r.name == g.name);
  CHECK(std::abs(r.camera.intrinsics.fx - g.camera.intrinsics.fx) < 1e-9);
  CHECK(std::abs(r.camera.intrinsics.fy - g.camera.intrinsics.fy) < 1e-9);
  CHECK(std::abs(r.camera.intrinsics.cx - g.camera.intrinsics.cx) < 1e-9);
  CHECK(std::abs(r.camera.intrinsics.cy - g.camera.intrinsics.cy) < 1e-9);
  CHECK(r.camera.intrinsics.width == g.camera.intrinsics.width);
  CHECK(r.camera.intrinsics.height == g.camera.intrinsics.height);
  CHECK((r.camera.cam_to_ego.translation - g.camera.cam_to_ego.translation).norm() < 1e-9);
  CHECK((r.camera.cam_to_ego.rotation - g.camera.cam_to_ego.rotation).norm() < 1e-9);
}

// The images' absolute difference (of 255): the largest channel mean and the largest pixel.
struct ImageDifference {
  double mean = 0, max = 0;
};
inline ImageDifference image_difference(const cv::Mat& a, const cv::Mat& b) {
  REQUIRE(a.size() == b.size());
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  const cv::Scalar mean = cv::mean(diff);
  ImageDifference d;
  d.mean = std::max({mean[0], mean[1], mean[2]});
  cv::minMaxLoc(diff.reshape(1), nullptr, &d.max);
  return d;
}

}  // namespace flexmap::testing
