#include "flexmap/data/av2/log_views.h"

#include "flexmap/data/dataset_index.h"

namespace flexmap::data::av2 {

Sample ring_gt_sample(const std::vector<geometry::MapElement>& patch, const Calibration& calibration,
                      const geometry::GtOptions& gt, double image_scale, const std::string& token) {
  Sample sample;
  sample.token = token;
  for (const auto& name : ring_cameras()) {
    CameraView view;
    view.name = name;
    view.camera = calibration.camera(name);
    view.camera.intrinsics = view.camera.intrinsics.scaled(image_scale, image_scale);
    view.image = cv::Mat(static_cast<int>(view.camera.intrinsics.height),
                         static_cast<int>(view.camera.intrinsics.width), CV_8UC3, cv::Scalar(96, 96, 96));
    view.gt = view_gt(patch, view.camera, gt, gt.eval_num_points(), token);
    sample.views.push_back(std::move(view));
  }
  return sample;
}

}  // namespace flexmap::data::av2
