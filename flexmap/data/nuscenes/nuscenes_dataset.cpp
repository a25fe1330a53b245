#include "flexmap/data/nuscenes/nuscenes_dataset.h"

#include <algorithm>
#include <map>
#include <mutex>
#include <thread>

#include "flexmap/core/error.h"
#include "flexmap/data/image_loader.h"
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
    : Dataset(std::move(options), split) {
  const auto& n = this->options().nuscenes();
  index_ = index_split(*shared_tables(this->options()), split_scenes(this->options(), split),
                       configured_channels(this->options()));
  throw_if_problems(index_, split_name(split));
  if (index_.samples.empty()) {
    throw input_error("nuScenes " + std::string(split_name(split)),
                      "the split has no samples (data.nuscenes.split_file, data.nuscenes." +
                          std::string(split == Split::kTrain ? "train_split" : "val_split") + ")");
  }
  layout_ = SceneLayout(index_.scene_lengths);
  const std::string split_label = split == Split::kTrain ? n.train_split() : n.val_split();
  cache_ = load_or_build_gt_cache(n.cache_folder() + "/gt_" + split_label + ".bin", index_, n.root(), n.version(),
                                  split_label, this->options().gt(),
                                  std::max(1, static_cast<int>(std::thread::hardware_concurrency())), show_progress);
}

std::string NuscenesDataset::token(int64_t index) const {
  if (index < 0 || index >= size()) throw input_error("nuScenes", "sample " + std::to_string(index) + " out of range");
  return index_.samples[static_cast<size_t>(index)].token;
}

Sample NuscenesDataset::load(int64_t index, const SampleRequest& request) const {
  const IndexedSample& s = index_.samples[static_cast<size_t>(index)];
  Sample out;
  out.token = s.token;
  out.index = index;
  out.scene = s.scene;
  out.frame = layout_.position(index);
  out.scene_name = index_.scene_names[static_cast<size_t>(s.scene)];
  out.timestamp = s.timestamp;
  out.ego_to_global = s.reference_to_global;
  const std::vector<std::string>& wanted = request.cameras.empty() ? index_.channels : request.cameras;
  const int64_t h = image_size()[0], w = image_size()[1];
  const int64_t p = request.num_points > 0 ? request.num_points : options().gt().num_points();
  const std::vector<geometry::MapElement> patch = cache_.elements(index);
  for (const auto& name : wanted) {
    const auto it = std::find(index_.channels.begin(), index_.channels.end(), name);
    if (it == index_.channels.end()) {
      throw input_error(s.token, "camera '" + name + "' is not a configured channel of this dataset");
    }
    const CameraFrame& f = s.cameras[static_cast<size_t>(it - index_.channels.begin())];
    CameraView view;
    view.name = name;
    view.camera.name = name;
    view.camera.intrinsics = geometry::Intrinsics::from_matrix(f.intrinsic, static_cast<double>(f.width),
                                                               static_cast<double>(f.height), s.token + ": " + name)
                                 .scaled(static_cast<double>(w) / static_cast<double>(f.width),
                                         static_cast<double>(h) / static_cast<double>(f.height));
    view.camera.cam_to_ego = f.cam_to_reference;
    view.ego_to_global = f.ego_to_global;
    view.gt = view_gt(patch, view.camera, options().gt(), p, s.token);
    if (request.with_images) {
      view.image = load_resized_image(root() + "/" + f.filename, f.width, f.height, h, w,
                                      options().nuscenes().reduced_decode(), "sample " + s.token);
    }
    out.views.push_back(std::move(view));
  }
  return out;
}

std::shared_ptr<const Dataset> make_nuscenes_dataset(const DataOptions& options, Split split) {
  return std::make_shared<const NuscenesDataset>(options, split);
}

}  // namespace flexmap::data::nuscenes
