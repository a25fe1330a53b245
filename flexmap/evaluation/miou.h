#pragma once
// Per-sample mIoU (docs/design.md section 4): per sample, the predictions of every active view (score >=
// score_threshold) and the union of the active views' GT are moved to the ego frame and drawn as
// lines of width line_width (m) on an H x W canvas over miou_range (ego frame: x forward along the
// width, y left up the height), a closed element (its first point repeated last) as a closed
// curve; IoU per class = sum over samples of |pred & gt| pixels / sum of |pred | gt| pixels
// (HDMapNet's accumulation), mean over the classes with a non-empty union. View -> ego uses each
// view's camera ("camera" metadata); when every view of a sample carries an
// "ego_pose", the views are moved through the global frame into the ego frame of the sample's first
// stream, so views taken at different times line up (the GT poses).
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "flexmap/evaluation/result_file.h"

namespace flexmap::evaluation {

struct MiouSettings {
  int64_t height = 200, width = 400;                       // canvas, px
  std::vector<double> range = {-60.0, -30.0, 60.0, 30.0};  // ego [x_min, y_min, x_max, y_max], m
  double line_width = 2.0;                                 // m
  double score_threshold = 0.4;
  int num_classes = 3;
};

struct MiouResult {
  std::vector<int64_t> intersection, union_px;  // [num_classes] pixel counts over all samples
  std::vector<std::optional<double>> iou;       // [num_classes]; nullopt when the union is empty
  std::optional<double> mean;
};

// A 2D rigid map p -> rotation * p + translation.
struct Pose2 {
  Eigen::Matrix2d rotation = Eigen::Matrix2d::Identity();
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  Eigen::Vector2d apply(const Eigen::Vector2d& p) const { return rotation * p + translation; }
  Pose2 operator*(const Pose2& o) const { return {rotation * o.rotation, rotation * o.translation + translation}; }
};
// The ground-plane part (yaw and x, y) of a 3D pose.
Pose2 planar(const geometry::Rigid3& pose);
// View frame -> ego frame of a camera (rotation only).
Pose2 view_to_ego(const geometry::CameraModel& camera);

// The line width in px: line_width over the mean of the two axes' metres per pixel (6.67 by default).
double line_width_px(const MiouSettings& s);
// The thickness passed to cv::polylines: the even t whose stroke (t + 1 px across, as OpenCV draws
// it) is closest to line_width_px; 1 below 2 px. Default: 6, a 7 px = 2.1 m stroke.
int cv_thickness(const MiouSettings& s);

// Lines (frame of the canvas, m: s.range) drawn into a CV_8U mask of 0 / 1, [height, width].
cv::Mat rasterize(const std::vector<geometry::Polyline>& lines, const MiouSettings& s);
// The same, drawn into an existing mask of s.height x s.width (pixels already set stay set).
void draw_lines(cv::Mat& mask, const std::vector<geometry::Polyline>& lines, const MiouSettings& s);

// The elements of frame f moved by `pose`, appended to out[class] (predictions below
// s.score_threshold and class ids outside [0, s.num_classes) are skipped).
void add_moved_lines(const ResultFrame& f, const Pose2& pose, bool is_pred, const MiouSettings& s,
                     std::vector<std::vector<geometry::Polyline>>& out);

// |a & b| and |a | b| of two 0 / 1 masks, added to intersection[c] and union_px[c].
void add_counts(const cv::Mat& gt, const cv::Mat& pred, size_t c, std::vector<int64_t>& intersection,
                std::vector<int64_t>& union_px);

// View -> reference ego transform of each view of one sample (see the file comment). Every frame
// needs "camera"; throws an input error naming the frame otherwise.
std::vector<Pose2> sample_view_poses(const std::vector<const ResultFrame*>& gt_views);

// Adds one sample's per-class pixel counts. gt_views[i] and pred_views[i] are the same view.
void accumulate_sample(const std::vector<const ResultFrame*>& gt_views,
                       const std::vector<const ResultFrame*>& pred_views, const MiouSettings& s,
                       std::vector<int64_t>& intersection, std::vector<int64_t>& union_px);

// IoU and mean from the pixel counts.
MiouResult miou_from_counts(std::vector<int64_t> intersection, std::vector<int64_t> union_px);

// Over all samples, on num_threads threads (0 = every core).
MiouResult sample_miou(const std::vector<std::vector<const ResultFrame*>>& gt_samples,
                       const std::vector<std::vector<const ResultFrame*>>& pred_samples, const MiouSettings& s,
                       int64_t num_threads);

}  // namespace flexmap::evaluation
