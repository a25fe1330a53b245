#include "flexmap/data/cached_gt_dataset.h"

#include <algorithm>

#include "flexmap/core/error.h"
#include "flexmap/core/text.h"
#include "flexmap/data/dataset_index.h"

namespace flexmap::data {

void CachedGtDataset::set_contents(std::vector<std::string> cameras, SceneLayout layout, GtCache cache) {
  cameras_ = std::move(cameras);
  layout_ = std::move(layout);
  cache_ = std::move(cache);
}

std::string CachedGtDataset::token(int64_t index) const {
  if (index < 0 || index >= size()) throw input_error(name_, "sample " + std::to_string(index) + " out of range");
  return frame(index).token;
}

Sample CachedGtDataset::load(int64_t index, const SampleRequest& request) const {
  Sample out = frame(index);
  out.index = index;
  out.frame = layout_.position(index);
  const std::vector<std::string>& wanted = request.cameras.empty() ? cameras_ : request.cameras;
  const int64_t p = request.num_points > 0 ? request.num_points : options().gt().num_points();
  const std::vector<geometry::MapElement> patch = cache_.elements(index);
  for (const auto& name : wanted) {
    const auto it = std::find(cameras_.begin(), cameras_.end(), name);
    if (it == cameras_.end()) {
      throw input_error(
          out.token, "camera '" + name + "' is not a configured camera of this dataset (" + join(cameras_, ", ") + ")");
    }
    const CameraSource source = camera(index, static_cast<size_t>(it - cameras_.begin()));
    const ImageFit image_fit = fit(source.intrinsics);
    CameraView view;
    view.name = name;
    view.camera.name = name;
    view.camera.intrinsics = image_fit.apply(source.intrinsics);
    view.camera.cam_to_ego = source.cam_to_ego;
    view.ego_to_global = source.ego_to_global;
    view.gt = view_gt(patch, view.camera, options().gt(), p, out.token);
    if (request.with_images) {
      view.image = load_fitted_image(source.image_path, image_fit, reduced_decode(), "sample " + out.token);
    }
    out.views.push_back(std::move(view));
  }
  return out;
}

}  // namespace flexmap::data
