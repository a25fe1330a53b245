#include "flexmap/data/av2/av2_dataset.h"

#include <algorithm>
#include <thread>

#include "flexmap/core/error.h"
#include "flexmap/data/av2/av2_gt.h"
#include "flexmap/data/av2/log_reader.h"

namespace flexmap::data::av2 {

std::vector<std::string> configured_ring_cameras(const DataOptions& options) {
  return configured_cameras(options, ring_cameras());
}

std::string split_label(const DataOptions& options, Split split) {
  return split == Split::kTrain ? options.av2().train_split() : options.av2().val_split();
}

int64_t split_interval(const DataOptions& options, Split split) {
  return split == Split::kTrain ? options.av2().train_interval() : options.av2().val_interval();
}

Av2SplitIndex index_split(const DataOptions& options, Split split, int threads) {
  const std::string label = split_label(options, split);
  return index_av2_split(options.av2(), label, split_logs(options.av2(), label), configured_ring_cameras(options),
                         split_interval(options, split), threads);
}

ImageFit image_fit(const DataOptions& options, const geometry::Intrinsics& native) {
  const auto w = static_cast<int64_t>(native.width), h = static_cast<int64_t>(native.height);
  const int64_t out_h = options.image_size()[0], out_w = options.image_size()[1];
  return options.av2().image_policy() == "stretch" ? fit_stretch(w, h, out_h, out_w)
                                                   : fit_crop(w, h, out_h, out_w, options.av2().crop_anchor_y());
}

Av2Dataset::Av2Dataset(DataOptions options, Split split, bool show_progress)
    : CachedGtDataset(std::move(options), split, "Argoverse 2") {
  const int threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const std::string label = split_label(this->options(), split);
  index_ = index_split(this->options(), split, threads);
  throw_if_problems(index_.problems, "Argoverse 2 " + label, "the logs");
  if (index_.samples.empty()) {
    throw input_error("Argoverse 2 " + label,
                      "the split has no samples (data.av2.root, data.av2.split_file, data.av2." +
                          std::string(split == Split::kTrain ? "train_split" : "val_split") + "; " +
                          std::to_string(index_.dropped_frames) + " frames dropped for a missing camera)");
  }
  set_contents(index_.cameras, SceneLayout(index_.log_lengths),
               load_or_build_av2_gt_cache(this->options().av2().cache_folder() + "/gt_" + label + ".bin", index_, label,
                                          this->options().gt(), threads, show_progress));
}

Sample Av2Dataset::frame(int64_t index) const {
  const Av2Sample& s = index_.samples[static_cast<size_t>(index)];
  Sample out;
  out.token = s.token;
  out.scene = s.log;
  out.scene_name = index_.log_ids[static_cast<size_t>(s.log)];
  out.timestamp = s.timestamp_ns / 1000;
  out.ego_to_global = s.reference_to_city;
  return out;
}

Av2Dataset::CameraSource Av2Dataset::camera(int64_t index, size_t camera) const {
  const Av2Sample& s = index_.samples[static_cast<size_t>(index)];
  const Av2CameraFrame& f = s.cameras[camera];
  return {f.intrinsics, f.cam_to_reference, f.ego_to_city,
          camera_image_path(index_.log_dirs[static_cast<size_t>(s.log)], index_.cameras[camera], f.timestamp_ns)};
}

std::shared_ptr<const Dataset> make_av2_dataset(const DataOptions& options, Split split) {
  return std::make_shared<const Av2Dataset>(options, split);
}

}  // namespace flexmap::data::av2
