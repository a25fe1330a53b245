#pragma once
// Argoverse 2 as a data::Dataset (data.dataset: av2; docs/datasets.md): the logs of a split
// indexed at their lidar sweeps (av2_index.h), the map archives through the GT cache, the ring
// cameras' JPEGs fitted to data.image_size by data.av2.image_policy. Construction indexes the
// split (every problem found is reported at once) and reads or builds its GT cache; a sample is
// built from them as every cached-GT dataset's is (cached_gt_dataset.h).
//
// Frames: a sample's ego frame (Sample::ego_to_global) is the ego pose at its sweep;
// CameraView::camera.cam_to_ego maps into it through the camera's own ego pose at its image's
// timestamp (CameraView::ego_to_global). Sample::timestamp is the sweep's, in us.
#include <memory>
#include <string>
#include <vector>

#include "flexmap/data/av2/av2_index.h"
#include "flexmap/data/cached_gt_dataset.h"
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

class Av2Dataset : public CachedGtDataset {
 public:
  Av2Dataset(DataOptions options, Split split, bool show_progress = true);

  const Av2SplitIndex& index() const { return index_; }

 protected:
  Sample frame(int64_t index) const override;
  CameraSource camera(int64_t index, size_t camera) const override;
  ImageFit fit(const geometry::Intrinsics& native) const override { return image_fit(options(), native); }
  bool reduced_decode() const override { return options().av2().reduced_decode(); }

 private:
  Av2SplitIndex index_;
};

std::shared_ptr<const Dataset> make_av2_dataset(const DataOptions& options, Split split);

}  // namespace flexmap::data::av2
