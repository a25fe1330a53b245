#pragma once
// Pictures of an evaluation (PNG): per-view BEV drawings (GT thick and pale, predictions thin in the
// class colour with their score), the camera image with GT and predictions projected on the ground
// (z = 0 of the ego frame) when the frame has "camera" metadata, and the assembled map of a whole
// scene (every sample's views moved to the global frame with the GT "ego_pose"s).
// Colours (BGR): divider orange, ped_crossing blue, boundary green; other classes grey.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexmap/evaluation/result_file.h"

namespace flexmap::evaluation {

struct DrawSettings {
  std::vector<std::string> classes = {"divider", "ped_crossing", "boundary"};
  std::vector<double> bev_range = {-30.0, -30.0, 30.0, 30.0};
  double px_per_m = 8.0;         // BEV drawing scale
  double score_threshold = 0.4;  // predictions below are not drawn
  int scene_max_px = 4000;       // longest side of a scene map
};

cv::Scalar class_colour(int cls);

// BEV of one view, view frame (+y up, +x right), with a legend and the frame key. `pred` may be null.
cv::Mat draw_bev_view(const ResultFrame& gt, const ResultFrame* pred, const DrawSettings& s);

// The camera picture: `image` (BGR; empty -> a grey canvas of the camera's image size, the image is
// resized to that size otherwise) with GT and predictions projected. Needs gt.camera (input error).
cv::Mat draw_camera_view(const ResultFrame& gt, const ResultFrame* pred, const cv::Mat& image, const DrawSettings& s);

// A scene: samples[i] are the GT frames of sample i's views, preds[i] the matching prediction frames
// (entries may be null). Needs "camera" and "ego_pose" on every GT frame (input error otherwise).
cv::Mat draw_scene_map(const std::vector<std::vector<const ResultFrame*>>& samples,
                       const std::vector<std::vector<const ResultFrame*>>& preds, const DrawSettings& s);

// PNG, written atomically.
void write_png(const std::string& path, const cv::Mat& image);

}  // namespace flexmap::evaluation
