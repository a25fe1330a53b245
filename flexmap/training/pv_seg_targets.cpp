#include "flexmap/training/pv_seg_targets.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "flexmap/core/error.h"
#include "flexmap/geometry/polyline.h"
#include "flexmap/geometry/view_frame.h"

namespace flexmap::training {
namespace {

constexpr double kMinDepth = 0.5;  // m in front of the camera
constexpr double kSpacing = 0.25;  // m between projected points (curves bend near the camera)
constexpr int kShift = 4;          // sub-cell precision bits of cv::line

}  // namespace

torch::Tensor pv_seg_mask(const std::vector<geometry::ViewElement>& elements, const geometry::CameraModel& camera,
                          int64_t height, int64_t width, int64_t num_classes, int thickness,
                          const std::string& context) {
  if (height < 1 || width < 1 || num_classes < 1 || thickness < 1) {
    throw runtime_error(context, "pv_seg_mask needs a positive grid, class count and thickness");
  }
  const auto& k = camera.intrinsics;
  const double sx = static_cast<double>(width) / k.width, sy = static_cast<double>(height) / k.height;
  std::vector<cv::Mat> planes;
  for (int64_t c = 0; c < num_classes; ++c)
    planes.emplace_back(static_cast<int>(height), static_cast<int>(width), CV_8UC1, cv::Scalar(0));
  for (const auto& e : elements) {
    if (e.cls < 0 || (num_classes > 1 && e.cls >= num_classes)) {
      throw input_error(context, "element class " + std::to_string(e.cls) + " has no pv_seg channel (" +
                                     std::to_string(num_classes) + " classes)");
    }
    const double length = e.points.size() < 2 ? 0.0 : geometry::polyline_length(e.points);
    if (!(length > 0)) continue;
    cv::Mat& plane = planes[static_cast<size_t>(num_classes == 1 ? 0 : e.cls)];
    const auto n = std::max<int64_t>(2, static_cast<int64_t>(std::ceil(length / kSpacing)) + 1);
    for (const auto& run :
         geometry::project_ground_points(camera, geometry::resample_by_length(e.points, n, context), kMinDepth)) {
      std::optional<cv::Point> prev;
      for (const auto& px : run) {
        // Pixel edges -> cell centres: cell i spans [i, i + 1) of the scaled image.
        const double u = std::clamp(px.x() * sx - 0.5, -1e4, 1e4), v = std::clamp(px.y() * sy - 0.5, -1e4, 1e4);
        const cv::Point pt(static_cast<int>(std::lround(u * (1 << kShift))),
                           static_cast<int>(std::lround(v * (1 << kShift))));
        if (prev) cv::line(plane, *prev, pt, cv::Scalar(1), thickness, cv::LINE_8, kShift);
        prev = pt;
      }
    }
  }
  // host: targets drawn with OpenCV by the loader's workers
  auto out = torch::empty({num_classes, height, width}, torch::kFloat32);
  for (int64_t c = 0; c < num_classes; ++c) {
    const cv::Mat& m = planes[static_cast<size_t>(c)];
    out[c].copy_(torch::from_blob(m.data, {height, width}, torch::kUInt8).to(torch::kFloat32));  // host: as above
  }
  return out;
}

}  // namespace flexmap::training
