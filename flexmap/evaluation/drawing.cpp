#include "flexmap/evaluation/drawing.h"

#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"
#include "flexmap/evaluation/miou.h"
#include "flexmap/geometry/view_frame.h"

namespace flexmap::evaluation {

namespace {

cv::Scalar pale(const cv::Scalar& c) { return {127 + c[0] / 2, 127 + c[1] / 2, 127 + c[2] / 2}; }

std::string score_text(double score) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%.2f", score);
  return buf;
}

template <class ToPixel>
void draw_elements(cv::Mat& img, const ResultFrame& f, bool is_pred, double score_threshold, const ToPixel& to_px,
                   bool labels) {
  for (const ResultElement& e : f.elements) {
    if (is_pred && e.score < score_threshold) continue;
    std::vector<cv::Point> pts;
    for (const auto& p : e.points) pts.push_back(to_px(p));
    const cv::Scalar c = class_colour(e.cls);
    cv::polylines(img, pts, false, is_pred ? c : pale(c), is_pred ? 1 : 4, cv::LINE_AA);
    if (is_pred && labels && !pts.empty()) {
      cv::putText(img, score_text(e.score), pts.front(), cv::FONT_HERSHEY_PLAIN, 0.8, c, 1, cv::LINE_AA);
    }
  }
}

void legend(cv::Mat& img, const std::vector<std::string>& classes, const std::string& title) {
  cv::putText(img, title, {6, 16}, cv::FONT_HERSHEY_PLAIN, 1.0, {0, 0, 0}, 1, cv::LINE_AA);
  for (size_t c = 0; c < classes.size(); ++c) {
    const int y = 34 + 16 * static_cast<int>(c);
    cv::line(img, {6, y - 4}, {26, y - 4}, class_colour(static_cast<int>(c)), 2);
    cv::putText(img, classes[c], {30, y}, cv::FONT_HERSHEY_PLAIN, 0.9, {0, 0, 0}, 1, cv::LINE_AA);
  }
  const int y = 34 + 16 * static_cast<int>(classes.size());
  cv::putText(img, "pale: GT, thin: prediction (score)", {6, y}, cv::FONT_HERSHEY_PLAIN, 0.9, {0, 0, 0}, 1,
              cv::LINE_AA);
}

}  // namespace

cv::Scalar class_colour(int cls) {
  switch (cls) {
    case 0:
      return {0, 140, 255};
    case 1:
      return {220, 60, 0};
    case 2:
      return {0, 170, 0};
    default:
      return {90, 90, 90};
  }
}

cv::Mat draw_bev_view(const ResultFrame& gt, const ResultFrame* pred, const DrawSettings& s) {
  const auto& r = s.bev_range;
  const int w = static_cast<int>(std::lround((r[2] - r[0]) * s.px_per_m));
  const int h = static_cast<int>(std::lround((r[3] - r[1]) * s.px_per_m));
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto to_px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - r[0]) * s.px_per_m)),
                     static_cast<int>(std::lround((r[3] - p.y()) * s.px_per_m)));
  };
  // The ego origin and the camera's forward direction (+y).
  cv::circle(img, to_px({0, 0}), 4, {0, 0, 0}, -1);
  cv::arrowedLine(img, to_px({0, 0}), to_px({0, 4}), {0, 0, 0}, 1);
  draw_elements(img, gt, false, 0, to_px, false);
  if (pred != nullptr) draw_elements(img, *pred, true, s.score_threshold, to_px, true);
  legend(img, s.classes, frame_key(gt.sample, gt.view));
  return img;
}

cv::Mat draw_camera_view(const ResultFrame& gt, const ResultFrame* pred, const cv::Mat& image, const DrawSettings& s) {
  if (!gt.camera) throw input_error(frame_key(gt.sample, gt.view), "a camera picture needs \"camera\" metadata");
  const geometry::CameraModel& cam = *gt.camera;
  const cv::Size size(static_cast<int>(std::lround(cam.intrinsics.width)),
                      static_cast<int>(std::lround(cam.intrinsics.height)));
  cv::Mat img;
  if (image.empty()) {
    img = cv::Mat(size, CV_8UC3, cv::Scalar(200, 200, 200));
  } else {
    cv::resize(image, img, size);
  }
  auto draw = [&](const ResultFrame& f, bool is_pred) {
    for (const ResultElement& e : f.elements) {
      if (is_pred && e.score < s.score_threshold) continue;
      // Densify so that long segments bend correctly at the image border and the near plane.
      const geometry::Polyline line =
          geometry::polyline_length(e.points) > 0 ? geometry::resample_by_length(e.points, 100) : e.points;
      const cv::Scalar c = is_pred ? class_colour(e.cls) : pale(class_colour(e.cls));
      for (const auto& run : geometry::project_ground_points(cam, line, 0.5)) {
        std::optional<cv::Point> prev;
        for (const auto& px : run) {
          const cv::Point pt(static_cast<int>(std::lround(std::clamp(px.x(), -1e4, 1e4))),
                             static_cast<int>(std::lround(std::clamp(px.y(), -1e4, 1e4))));
          if (prev) cv::line(img, *prev, pt, c, is_pred ? 2 : 5, cv::LINE_AA);
          prev = pt;
        }
      }
    }
  };
  draw(gt, false);
  if (pred != nullptr) draw(*pred, true);
  legend(img, s.classes, frame_key(gt.sample, gt.view));
  return img;
}

cv::Mat draw_scene_map(const std::vector<std::vector<const ResultFrame*>>& samples,
                       const std::vector<std::vector<const ResultFrame*>>& preds, const DrawSettings& s) {
  std::vector<std::vector<Pose2>> poses(samples.size());
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (size_t i = 0; i < samples.size(); ++i) {
    for (const ResultFrame* f : samples[i]) {
      if (!f->camera || !f->ego_pose) {
        throw input_error(frame_key(f->sample, f->view), "a scene map needs \"camera\" and \"ego_pose\" metadata");
      }
      poses[i].push_back(planar(*f->ego_pose) * view_to_ego(*f->camera));
      for (const ResultElement& e : f->elements) {
        for (const auto& p : e.points) {
          const Eigen::Vector2d q = poses[i].back().apply(p);
          x0 = std::min(x0, q.x()), x1 = std::max(x1, q.x()), y0 = std::min(y0, q.y()), y1 = std::max(y1, q.y());
        }
      }
      const Eigen::Vector2d c = planar(*f->ego_pose).translation;
      x0 = std::min(x0, c.x()), x1 = std::max(x1, c.x()), y0 = std::min(y0, c.y()), y1 = std::max(y1, c.y());
    }
  }
  if (x0 > x1) return cv::Mat(64, 64, CV_8UC3, cv::Scalar(255, 255, 255));
  x0 -= 5, y0 -= 5, x1 += 5, y1 += 5;
  const double scale = std::min(s.px_per_m, s.scene_max_px / std::max(x1 - x0, y1 - y0));
  // The legend gets its own band above the map.
  const int band = 24 + 16 * static_cast<int>(s.classes.size());
  const int map_w = static_cast<int>(std::ceil((x1 - x0) * scale)) + 1;
  const int map_h = static_cast<int>(std::ceil((y1 - y0) * scale)) + 1;
  cv::Mat canvas(map_h + band, std::max(map_w, 320), CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat img = canvas(cv::Rect(0, band, map_w, map_h));
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t i = 0; i < samples.size(); ++i) {
      for (size_t v = 0; v < samples[i].size(); ++v) {
        const Pose2& pose = poses[i][v];
        auto to_px = [&](const Eigen::Vector2d& p) {
          const Eigen::Vector2d q = pose.apply(p);
          return cv::Point(static_cast<int>(std::lround((q.x() - x0) * scale)),
                           static_cast<int>(std::lround((y1 - q.y()) * scale)));
        };
        if (pass == 0) draw_elements(img, *samples[i][v], false, 0, to_px, false);
        if (pass == 1 && i < preds.size() && v < preds[i].size() && preds[i][v] != nullptr) {
          draw_elements(img, *preds[i][v], true, s.score_threshold, to_px, false);
        }
      }
      if (pass == 1 && !samples[i].empty()) {
        const Eigen::Vector2d c = planar(*samples[i].front()->ego_pose).translation;
        cv::circle(
            img,
            {static_cast<int>(std::lround((c.x() - x0) * scale)), static_cast<int>(std::lround((y1 - c.y()) * scale))},
            2, {0, 0, 0}, -1);
      }
    }
  }
  legend(canvas, s.classes,
         samples.empty() || samples.front().empty() ? "scene" : "scene " + samples.front().front()->scene);
  return canvas;
}

void write_png(const std::string& path, const cv::Mat& image) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", image, buf)) throw runtime_error(path, "PNG encoding failed");
  write_file_atomic(path, std::string(buf.begin(), buf.end()));
}

}  // namespace flexmap::evaluation
