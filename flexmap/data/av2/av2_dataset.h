#pragma once
// Argoverse 2 as a data::Dataset (data.dataset: av2; docs/datasets.md): the logs of a split
// indexed at their lidar sweeps (av2_index.h), the map archives through the GT cache, the ring
// cameras' JPEGs fitted to data.image_size by data.av2.image_policy. Construction indexes the
// split (every problem found is reported at once) and reads or builds its GT cache; `sample`
// decodes the requested cameras' images and runs steps 2-4 of the GT pipeline on the cached
// patch elements.
//
// Frames: a sample's ego frame (Sample::ego_to_global) is the ego pose at its sweep;
// CameraView::camera.cam_to_ego maps into it through the camera's own ego pose at its image's
// timestamp (CameraView::ego_to_global). Sample::timestamp is the sweep's, in us.
#include <memory>
#include <string>
#include <vector>

#include "flexmap/data/av2/av2_index.h"
#include "flexmap/data/dataset.h"
#include "flexmap/data/gt_cache.h"
#include "flexmap/data/image_loader.h"

namespace flexmap::data::av2 {

// The ring cameras the configurations of data.camera_configs use, in rig order.
std::vector<std::string> configured_ring_cameras(const DataOptions& options);
// The split's name and sweep interval (data.av2.train_split / val_split, train_interval / val_interval).
std::string split_label(const DataOptions& options, Split split);
int64_t split_interval(const DataOptions& options, Split split);
// The index of a split of data.av2 (excluded logs left out), on `threads` threads.
Av2SplitIndex index_split(const DataOptions& options, Split split, int threads);
// How a camera's image reaches data.image_size (data.av2.image_policy).
ImageFit image_fit(const DataOptions& options, const geometry::Intrinsics& native);

class Av2Dataset : public Dataset {
 public:
  Av2Dataset(DataOptions options, Split split, bool show_progress = true);

  const SceneLayout& scenes() const override { return layout_; }
  std::vector<std::string> camera_names() const override { return index_.cameras; }
  std::string token(int64_t index) const override;
  const Av2SplitIndex& index() const { return index_; }
  const GtCache& gt_cache() const { return cache_; }

 protected:
  Sample load(int64_t index, const SampleRequest& request) const override;

 private:
  Av2SplitIndex index_;
  SceneLayout layout_;
  GtCache cache_;
};

std::shared_ptr<const Dataset> make_av2_dataset(const DataOptions& options, Split split);

}  // namespace flexmap::data::av2
