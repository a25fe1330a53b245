#pragma once
// nuScenes as a data::Dataset (data.dataset: nuscenes; docs/datasets.md): the v1.0 tables, the
// map expansion through the GT cache, the key-frame JPEGs. Construction reads the tables (shared
// between the splits of one process), indexes the split (every problem found is reported at once)
// and reads or builds the split's GT cache; a sample is built from them as every cached-GT
// dataset's is (cached_gt_dataset.h).
//
// Frames: a sample's ego frame (Sample::ego_to_global) is MapTR's patch frame at its LIDAR_TOP key
// frame (nuscenes_index.h, geometry/patch_frame.h); CameraView::camera.cam_to_ego maps into it
// through the camera's own ego pose at its own timestamp (CameraView::ego_to_global).
#include <memory>
#include <string>
#include <vector>

#include "flexmap/data/cached_gt_dataset.h"
#include "flexmap/data/nuscenes/nuscenes_index.h"

namespace flexmap::data::nuscenes {

// The camera channels of the nuScenes rig, in rig order.
const std::vector<std::string>& rig_channels();
// The channels the configurations of data.camera_configs use, in rig order (others after them).
std::vector<std::string> configured_channels(const DataOptions& options);
// The scene names of a split (data.nuscenes.train_split / val_split in data.nuscenes.split_file).
std::vector<std::string> split_scenes(const DataOptions& options, Split split);
// The tables of data.nuscenes.root / version, read once per process while someone holds them
// (flexmap_prepare keeps its preflight's load for the datasets it builds next). A dataset keeps
// only its index: holding the tables (0.5 GiB for v1.0-trainval) in every training process would
// cost more than reading them again (6 s).
std::shared_ptr<const NuscenesTables> shared_tables(const DataOptions& options);
// Throws flexmap::Error (kInput) listing the first problems of `index` and their count.
void throw_if_problems(const SplitIndex& index, const std::string& split);

class NuscenesDataset : public CachedGtDataset {
 public:
  NuscenesDataset(DataOptions options, Split split, bool show_progress = true);

  const SplitIndex& index() const { return index_; }
  std::string root() const { return options().nuscenes().root(); }

 protected:
  Sample frame(int64_t index) const override;
  CameraSource camera(int64_t index, size_t camera) const override;
  // The whole image stretched to data.image_size (image_loader.h).
  ImageFit fit(const geometry::Intrinsics& native) const override;
  bool reduced_decode() const override { return options().nuscenes().reduced_decode(); }

 private:
  SplitIndex index_;
};

std::shared_ptr<const Dataset> make_nuscenes_dataset(const DataOptions& options, Split split);

}  // namespace flexmap::data::nuscenes
