#pragma once
// A small in-memory data::Dataset for tests of the code that reads datasets only through the
// interface: scenes of any lengths, two cameras, flat images whose colour encodes the sample
// index, one divider per view whose position encodes it too, and a log of the loaded indices.
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexmap/core/error.h"
#include "flexmap/data/dataset.h"

namespace flexmap::testing {

class MemoryDataset : public data::Dataset {
 public:
  MemoryDataset(data::DataOptions options, const std::vector<int64_t>& scene_lengths)
      : Dataset(std::move(options), data::Split::kVal), layout_(scene_lengths) {}

  const data::SceneLayout& scenes() const override { return layout_; }
  std::vector<std::string> camera_names() const override { return {"CAM_FRONT", "CAM_BACK"}; }
  std::string token(int64_t index) const override { return "mem-" + std::to_string(index); }

  // Red channel of sample `index`'s images.
  static int red(int64_t index) { return static_cast<int>(index % 250); }
  // The indices load() was called with, in call order.
  std::vector<int64_t> loaded() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return loaded_;
  }
  void clear_log() const {
    std::lock_guard<std::mutex> lock(mutex_);
    loaded_.clear();
  }

 protected:
  data::Sample load(int64_t index, const data::SampleRequest& request) const override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      loaded_.push_back(index);
    }
    data::Sample s;
    s.token = token(index);
    s.index = index;
    s.scene = layout_.scene_of(index);
    s.frame = layout_.position(index);
    s.scene_name = "scene-" + std::to_string(layout_.scene_length(s.scene));
    s.timestamp = 1000000 * index;
    const auto names = request.cameras.empty() ? camera_names() : request.cameras;
    const auto& size = image_size();
    const int64_t points = request.num_points > 0 ? request.num_points : options().gt().num_points();
    for (const auto& name : names) {
      if (name != "CAM_FRONT" && name != "CAM_BACK") throw input_error(s.token, "no camera '" + name + "'");
      data::CameraView v;
      v.name = name;
      v.camera.name = name;
      v.camera.intrinsics = {50, 50, size[1] / 2.0, size[0] / 2.0, double(size[1]), double(size[0])};
      if (request.with_images) {
        v.image = cv::Mat(static_cast<int>(size[0]), static_cast<int>(size[1]), CV_8UC3,
                          cv::Scalar(red(index), name == "CAM_FRONT" ? 10 : 20, 30));
      }
      geometry::ViewElement e;
      e.cls = geometry::kDivider;
      for (int64_t p = 0; p < points; ++p) {
        e.points.emplace_back(static_cast<double>(index % 20) - 10.0, -20.0 + 40.0 * p / (points - 1));
      }
      v.gt.push_back(e);
      s.views.push_back(std::move(v));
    }
    return s;
  }

 private:
  data::SceneLayout layout_;
  mutable std::mutex mutex_;
  mutable std::vector<int64_t> loaded_;
};

}  // namespace flexmap::testing
