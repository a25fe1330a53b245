#include "flexmap/evaluation/miou.h"

#include <cmath>
#include <mutex>

#include <opencv2/imgproc.hpp>

#include "flexmap/core/error.h"
#include "flexmap/core/threading/parallel_for.h"
#include "flexmap/geometry/polyline.h"
#include "flexmap/geometry/view_frame.h"

namespace flexmap::evaluation {

namespace {
constexpr int kShift = 4;  // fixed-point bits of cv::polylines coordinates
}

Pose2 planar(const geometry::Rigid3& pose) {
  const double yaw = pose.yaw();
  Pose2 p;
  p.rotation << std::cos(yaw), -std::sin(yaw), std::sin(yaw), std::cos(yaw);
  p.translation = pose.translation.head<2>();
  return p;
}

Pose2 view_to_ego(const geometry::CameraModel& camera) {
  Pose2 p;
  p.rotation = geometry::ego_to_view(camera).transpose();
  return p;
}

double line_width_px(const MiouSettings& s) {
  const double mx = (s.range[2] - s.range[0]) / static_cast<double>(s.width);
  const double my = (s.range[3] - s.range[1]) / static_cast<double>(s.height);
  return s.line_width / (0.5 * (mx + my));
}

int cv_thickness(const MiouSettings& s) {
  // OpenCV's thick strokes cover t + 1 pixels across for an even t (t + 2 for an odd t > 1).
  const double w = line_width_px(s);
  if (w < 2.0) return 1;
  return std::max(2, 2 * static_cast<int>(std::lround((w - 1.0) / 2.0)));
}

cv::Mat rasterize(const std::vector<geometry::Polyline>& lines, const MiouSettings& s) {
  cv::Mat mask = cv::Mat::zeros(static_cast<int>(s.height), static_cast<int>(s.width), CV_8U);
  draw_lines(mask, lines, s);
  return mask;
}

void add_moved_lines(const ResultFrame& f, const Pose2& pose, bool is_pred, const MiouSettings& s,
                     std::vector<std::vector<geometry::Polyline>>& out) {
  for (const ResultElement& e : f.elements) {
    if (is_pred && e.score < s.score_threshold) continue;
    if (e.cls < 0 || e.cls >= s.num_classes) continue;  // ids are checked when the file is read
    geometry::Polyline line;
    line.reserve(e.points.size());
    for (const auto& p : e.points) line.push_back(pose.apply(p));
    out[static_cast<size_t>(e.cls)].push_back(std::move(line));
  }
}

void add_counts(const cv::Mat& gt, const cv::Mat& pred, size_t c, std::vector<int64_t>& intersection,
                std::vector<int64_t>& union_px) {
  cv::Mat both, any;
  cv::bitwise_and(gt, pred, both);
  cv::bitwise_or(gt, pred, any);
  intersection[c] += cv::countNonZero(both);
  union_px[c] += cv::countNonZero(any);
}

void draw_lines(cv::Mat& mask, const std::vector<geometry::Polyline>& lines, const MiouSettings& s) {
  const double sx = static_cast<double>(s.width) / (s.range[2] - s.range[0]);
  const double sy = static_cast<double>(s.height) / (s.range[3] - s.range[1]);
  const double scale = static_cast<double>(1 << kShift);
  const int thickness = cv_thickness(s);
  std::vector<cv::Point> pts;
  for (const auto& line : lines) {
    pts.clear();
    for (const auto& p : line) {
      // Pixel centres at integer + 0.5: column from x, row from y (up = +y).
      const double col = (p.x() - s.range[0]) * sx - 0.5;
      const double row = (s.range[3] - p.y()) * sy - 0.5;
      // Far-away points are clamped well outside the canvas (fixed-point overflow otherwise).
      const double lim = 4.0 * static_cast<double>(std::max(s.width, s.height));
      pts.emplace_back(static_cast<int>(std::lround(std::clamp(col, -lim, lim) * scale)),
                       static_cast<int>(std::lround(std::clamp(row, -lim, lim) * scale)));
    }
    if (pts.size() < 2) continue;
    // A closed element (its first point repeated last: a crossing, a boundary loop) is drawn as a
    // closed curve, so that its closing side is drawn whichever vertex it starts at.
    const bool closed = geometry::is_closed(line, 1e-6);  // as the AP's clip decides
    if (closed) pts.pop_back();
    // Vertices within a quarter pixel of the simplified line are dropped (resampled elements carry
    // ~3 points per pixel; every vertex of a thick polyline costs a round joint).
    cv::approxPolyDP(std::vector<cv::Point>(pts), pts, 0.25 * scale, closed);
    cv::polylines(mask, pts, closed, cv::Scalar(1), thickness, cv::LINE_8, kShift);
  }
}

std::vector<Pose2> sample_view_poses(const std::vector<const ResultFrame*>& gt_views) {
  bool all_posed = !gt_views.empty();
  for (const ResultFrame* f : gt_views) {
    if (!f->camera) {
      throw input_error(frame_key(f->sample, f->view),
                        "mIoU needs the ground-truth frame's \"camera\" metadata (docs/evaluation.md); "
                        "set eval.miou=off to score AP only");
    }
    all_posed = all_posed && f->ego_pose.has_value();
  }
  std::vector<Pose2> poses;
  Pose2 global_to_ref;
  if (all_posed) {
    const Pose2 ref = planar(*gt_views.front()->ego_pose);
    global_to_ref.rotation = ref.rotation.transpose();
    global_to_ref.translation = -(ref.rotation.transpose() * ref.translation);
  }
  for (const ResultFrame* f : gt_views) {
    const Pose2 v2e = view_to_ego(*f->camera);
    poses.push_back(all_posed ? global_to_ref * planar(*f->ego_pose) * v2e : v2e);
  }
  return poses;
}

void accumulate_sample(const std::vector<const ResultFrame*>& gt_views,
                       const std::vector<const ResultFrame*>& pred_views, const MiouSettings& s,
                       std::vector<int64_t>& intersection, std::vector<int64_t>& union_px) {
  const std::vector<Pose2> poses = sample_view_poses(gt_views);
  std::vector<std::vector<geometry::Polyline>> gt(static_cast<size_t>(s.num_classes)),
      pred(static_cast<size_t>(s.num_classes));
  for (size_t v = 0; v < gt_views.size(); ++v) {
    add_moved_lines(*gt_views[v], poses[v], false, s, gt);
    if (pred_views[v] != nullptr) add_moved_lines(*pred_views[v], poses[v], true, s, pred);
  }
  for (int c = 0; c < s.num_classes; ++c) {
    add_counts(rasterize(gt[static_cast<size_t>(c)], s), rasterize(pred[static_cast<size_t>(c)], s),
               static_cast<size_t>(c), intersection, union_px);
  }
}

MiouResult miou_from_counts(std::vector<int64_t> intersection, std::vector<int64_t> union_px) {
  MiouResult r;
  r.intersection = std::move(intersection);
  r.union_px = std::move(union_px);
  double sum = 0;
  int n = 0;
  for (size_t c = 0; c < r.union_px.size(); ++c) {
    if (r.union_px[c] > 0) {
      r.iou.emplace_back(static_cast<double>(r.intersection[c]) / static_cast<double>(r.union_px[c]));
      sum += *r.iou.back();
      ++n;
    } else {
      r.iou.emplace_back(std::nullopt);
    }
  }
  if (n > 0) r.mean = sum / n;
  return r;
}

MiouResult sample_miou(const std::vector<std::vector<const ResultFrame*>>& gt_samples,
                       const std::vector<std::vector<const ResultFrame*>>& pred_samples, const MiouSettings& s,
                       int64_t num_threads) {
  if (gt_samples.size() != pred_samples.size()) throw runtime_error("mIoU", "GT and prediction sample counts differ");
  const size_t nc = static_cast<size_t>(s.num_classes);
  std::vector<int64_t> inter(nc, 0), uni(nc, 0);
  std::mutex mutex;
  threading::parallel_for(
      gt_samples.size(), num_threads,
      [&](size_t i) {
        std::vector<int64_t> a(nc, 0), b(nc, 0);
        accumulate_sample(gt_samples[i], pred_samples[i], s, a, b);
        std::lock_guard<std::mutex> lock(mutex);
        for (size_t c = 0; c < nc; ++c) {
          inter[c] += a[c];
          uni[c] += b[c];
        }
      },
      4);
  return miou_from_counts(std::move(inter), std::move(uni));
}

}  // namespace flexmap::evaluation
