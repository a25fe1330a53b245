#pragma once
// Options of the data side (YAML node `data`): which dataset, the ground-truth pipeline settings
// (data.gt, geometry/gt_options.h) and the named camera configurations (docs/design.md section 3).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"
#include "flexmap/data/av2/av2_options.h"
#include "flexmap/data/nuscenes/nuscenes_options.h"
#include "flexmap/data/synthetic/synthetic_options.h"
#include "flexmap/geometry/gt_options.h"

namespace flexmap::data {

using CameraConfigMap = std::map<std::string, std::vector<std::string>>;

// The named nuScenes configurations (docs/design.md section 3); also the synthetic world's stream names.
inline CameraConfigMap nuscenes_camera_configs() {
  return {{"front", {"CAM_FRONT"}},
          {"back", {"CAM_BACK"}},
          {"front_back", {"CAM_FRONT", "CAM_BACK"}},
          {"all6", {"CAM_FRONT", "CAM_FRONT_LEFT", "CAM_FRONT_RIGHT", "CAM_BACK", "CAM_BACK_LEFT", "CAM_BACK_RIGHT"}},
          {"front3", {"CAM_FRONT", "CAM_FRONT_LEFT", "CAM_FRONT_RIGHT"}},
          {"back3", {"CAM_BACK", "CAM_BACK_LEFT", "CAM_BACK_RIGHT"}},
          {"sides", {"CAM_FRONT_LEFT", "CAM_FRONT_RIGHT", "CAM_BACK_LEFT", "CAM_BACK_RIGHT"}},
          {"four", {"CAM_FRONT", "CAM_FRONT_LEFT", "CAM_FRONT_RIGHT", "CAM_BACK"}}};
}

struct DataOptions {
  TORCH_ARG(std::string, dataset) = "synthetic";             // synthetic | nuscenes | av2
  TORCH_ARG(std::vector<int64_t>, image_size) = {294, 518};  // [H, W], multiples of 14
  TORCH_ARG(geometry::GtOptions, gt) = {};
  // Named camera configurations: name -> camera streams. The default is the nuScenes set of
  // docs/design.md section 3; configs/_base_/cameras/av2.yaml replaces it for Argoverse 2.
  TORCH_ARG(CameraConfigMap, camera_configs) = nuscenes_camera_configs();
  TORCH_ARG(SyntheticOptions, synthetic) = {};  // the built-in world (dataset: synthetic)
  TORCH_ARG(NuscenesOptions, nuscenes) = {};    // dataset: nuscenes
  TORCH_ARG(Av2Options, av2) = {};              // dataset: av2

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, dataset, image_size, gt, camera_configs, synthetic, nuscenes, av2)
    // `dataset` is one of the registry's names (flexmap/data/registry/dataset_registry.h), checked
    // when an experiment is loaded (experiment/experiment_config.cpp) and by data::make_dataset.
    v.check(image_size().size() == 2, "image_size", "must be [H, W]");
    v.check(image_size().size() == 2 && image_size()[0] > 0 && image_size()[0] % 14 == 0 && image_size()[1] > 0 &&
                image_size()[1] % 14 == 0,
            "image_size", "H and W must be positive multiples of 14");
    for (const auto& kv : camera_configs()) {
      v.check(!kv.second.empty(), "camera_configs", "configuration '" + kv.first + "' lists no camera");
    }
  }
};

}  // namespace flexmap::data
