#include "flexmap/data/nuscenes/nuscenes_dataset.h"

#include <algorithm>
#include <map>
#include <mutex>
#include <thread>

#include "flexmap/core/error.h"
#include "flexmap/data/nuscenes/nuscenes_gt.h"

namespace flexmap::data::nuscenes {

const std::vector<std::string>& rig_channels() {
  static const std::vector<std::string> channels = nuscenes_camera_configs().at("all6");  // the rig order
  return channels;
}

std::vector<std::string> configured_channels(const DataOptions& options) {
  return configured_cameras(options, rig_channels());
}

std::vector<std::string> split_scenes(const DataOptions& options, Split split) {
  const auto& n = options.nuscenes();
  return read_split_list(n.split_file(), split == Split::kTrain ? n.train_split() : n.val_split());
}

std::shared_ptr<const NuscenesTables> shared_tables(const DataOptions& options) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, std::string>, std::weak_ptr<const NuscenesTables>> loaded;
  const auto key = std::make_pair(options.nuscenes().root(), options.nuscenes().version());
  std::lock_guard<std::mutex> lock(mutex);
  if (auto t = loaded[key].lock()) return t;
  auto t = std::make_shared<const NuscenesTables>(NuscenesTables::load(key.first, key.second));
  loaded[key] = t;
  return t;
}

void throw_if_problems(const SplitIndex& index, const std::string& split) {
  data::throw_if_problems(index.problems, "nuScenes " + split, "the tables");
}

NuscenesDataset::NuscenesDataset(DataOptions options, Split split, bool show_progress)
    : CachedGtDataset(std::move(options), split, "nuScenes") {
  const auto& n = this->options().nuscenes();
  index_ = index_split(*shared_tables(this->options()), split_scenes(this->options(), split),
                       configured_channels(this->options()));
  throw_if_problems(index_, split_name(split));
  if (index_.samples.empty()) {
    throw input_error("nuScenes " + std::string(split_name(split)),
                      "the split has no samples (data.nuscenes.split_file, data.nuscenes." +
                          std::string(split == Split::kTrain ? "train_split" : "val_split") + ")");
  }
  const std::string split_label = split == Split::kTrain ? n.train_split() : n.val_split();
  set_contents(
      index_.channels, SceneLayout(index_.scene_lengths),
      load_or_build_gt_cache(n.cache_folder() + "/gt_" + split_label + ".bin", index_, n.root(), n.version(),
                             split_label, this->options().gt(),
                             std::max(1, static_cast<int>(std::thread::hardware_concurrency())), show_progress));
}

Sample NuscenesDataset::frame(int64_t index) const {
  const IndexedSample& s = index_.samples[static_cast<size_t>(index)];
  Sample out;
  out.token = s.token;
  out.scene = s.scene;
  out.scene_name = index_.scene_names[static_cast<size_t>(s.scene)];
  out.timestamp = s.timestamp;
  out.ego_to_global = s.reference_to_global;
  return out;
}

NuscenesDataset::CameraSource NuscenesDataset::camera(int64_t index, size_t camera) const {
  const IndexedSample& s = index_.samples[static_cast<size_t>(index)];
  const CameraFrame& f = s.cameras[camera];
  return {geometry::Intrinsics::from_matrix(f.intrinsic, static_cast<double>(f.width), static_cast<double>(f.height),
                                            s.token + ": " + f.channel),
          f.cam_to_reference, f.ego_to_global, root() + "/" + f.filename};
}

ImageFit NuscenesDataset::fit(const geometry::Intrinsics& native) const {
  return fit_stretch(static_cast<int64_t>(native.width), static_cast<int64_t>(native.height), image_size()[0],
                     image_size()[1]);
}

std::shared_ptr<const Dataset> make_nuscenes_dataset(const DataOptions& options, Split split) {
  return std::make_shared<const NuscenesDataset>(options, split);
}

}  // namespace flexmap::data::nuscenes
