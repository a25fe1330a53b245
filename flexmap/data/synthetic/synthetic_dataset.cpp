#include "flexmap/data/synthetic/synthetic_dataset.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "flexmap/core/error.h"
#include "flexmap/data/synthetic/random.h"
#include "flexmap/data/synthetic/rigs.h"

namespace flexmap::data::synthetic {

const char* split_name(Split split) { return split == Split::kTrain ? "train" : "val"; }

SyntheticDataset::SyntheticDataset(DataOptions options, Split split) : options_(std::move(options)), split_(split) {
  rig_cameras(options_.synthetic());  // validates the rig name / custom cameras
}

int64_t SyntheticDataset::size() const {
  return split_ == Split::kTrain ? options_.synthetic().num_train_samples() : options_.synthetic().num_val_samples();
}

int64_t SyntheticDataset::num_scenes() const { return (size() + frames_per_scene() - 1) / frames_per_scene(); }

std::vector<std::string> SyntheticDataset::camera_names() const {
  std::vector<std::string> names;
  for (const auto& c : rig_cameras(options_.synthetic())) names.push_back(c.name());
  return names;
}

double SyntheticDataset::texel_size() const {
  if (options_.synthetic().texel_size() > 0) return options_.synthetic().texel_size();
  // About one texel per pixel at 6 m from a 70 deg camera, within [0.04, 0.12] m.
  const double width = static_cast<double>(options_.image_size()[1]);
  return std::clamp(0.06 * 518.0 / width, 0.04, 0.12);
}

SyntheticScene SyntheticDataset::scene(int64_t scene) const {
  if (scene < 0 || scene >= num_scenes()) {
    throw input_error("synthetic " + std::string(split_name(split_)),
                      "scene " + std::to_string(scene) + " out of range [0, " + std::to_string(num_scenes()) + ")");
  }
  const auto& o = options_.synthetic();
  SyntheticScene s;
  s.scene = scene;
  s.seed = mix_seed({static_cast<uint64_t>(o.seed()), static_cast<uint64_t>(split_), static_cast<uint64_t>(scene)});
  s.network = generate_road_network(o.world(), mix_seed({s.seed, static_cast<uint64_t>(Stream::kWorld)}),
                                    required_road_length(o));
  s.layers = to_map_layers(s.network);
  Rng traj_rng(mix_seed({s.seed, static_cast<uint64_t>(Stream::kTrajectory)}));
  s.trajectory = draw_trajectory(s.network.roads[0], o, traj_rng);
  Rng rig_rng(mix_seed({s.seed, static_cast<uint64_t>(Stream::kRig)}));
  s.rig = make_scene_rig(o, options_.image_size()[0], options_.image_size()[1], rig_rng);
  Rng look_rng(mix_seed({s.seed, static_cast<uint64_t>(Stream::kLook)}));
  s.look = draw_scene_look(o, look_rng);
  s.photometric = draw_photometric(o.photometric(), look_rng);
  return s;
}

std::string SyntheticDataset::token(int64_t index) const {
  const std::string seed = std::to_string(options_.synthetic().seed());
  return split_ == Split::kTrain ? "synth-" + seed + "-" + std::to_string(index)
                                 : "synth-" + seed + "-val-" + std::to_string(index);
}

int64_t SyntheticDataset::timestamp(int64_t scene, int64_t frame) const {
  const double dt = options_.synthetic().frame_interval();
  return 1600000000000000LL + static_cast<int64_t>(split_) * 500000000000LL + scene * 1000000000LL +
         static_cast<int64_t>(std::llround(static_cast<double>(frame) * dt * 1e6));
}

geometry::Rigid3 SyntheticDataset::ego_pose(const SyntheticScene& scene, int64_t frame) const {
  return synthetic::ego_pose(scene.network.roads[0], scene.trajectory,
                             static_cast<double>(frame) * options_.synthetic().frame_interval());
}

SyntheticSample SyntheticDataset::sample(int64_t index, const std::vector<std::string>& cameras, int64_t num_points,
                                         bool with_images) const {
  if (index < 0 || index >= size()) {
    throw input_error("synthetic " + std::string(split_name(split_)),
                      "sample " + std::to_string(index) + " out of range [0, " + std::to_string(size()) + ")");
  }
  return sample(scene(index / frames_per_scene()), index % frames_per_scene(), cameras, num_points, with_images);
}

SyntheticSample SyntheticDataset::sample(const SyntheticScene& scene, int64_t frame,
                                         const std::vector<std::string>& cameras, int64_t num_points,
                                         bool with_images) const {
  const auto& o = options_.synthetic();
  SyntheticSample out;
  out.index = scene.scene * frames_per_scene() + frame;
  out.scene = scene.scene;
  out.frame = frame;
  out.token = token(out.index);
  out.timestamp = timestamp(scene.scene, frame);
  out.ego_to_global = ego_pose(scene, frame);

  std::vector<geometry::CameraModel> selected;
  if (cameras.empty()) {
    selected = scene.rig;
  } else {
    for (const auto& name : cameras) {
      auto it = std::find_if(scene.rig.begin(), scene.rig.end(), [&](const auto& c) { return c.name == name; });
      if (it == scene.rig.end()) throw input_error(out.token, "camera '" + name + "' is not in the rig '" + o.rig() + "'");
      selected.push_back(*it);
    }
  }
  const int64_t p = num_points > 0 ? num_points : options_.gt().num_points();
  auto gt = geometry::build_views_gt(scene.layers, out.ego_to_global, selected, options_.gt(), p, out.token);

  std::optional<GroundTexture> ground;
  if (with_images) {
    Eigen::Vector2d lo, hi;
    visible_ground_box(selected, out.ego_to_global, o.render_distance(), 3.0, lo, hi);
    ground.emplace(scene.network, scene.look, lo, hi, texel_size());
  }
  RenderSettings settings;
  settings.render_distance = o.render_distance();
  for (size_t v = 0; v < selected.size(); ++v) {
    SyntheticView view;
    view.name = selected[v].name;
    view.camera = selected[v];
    view.gt = std::move(gt[v]);
    if (with_images) {
      // Per image: a small exposure / white-balance change around the scene's, and fresh noise.
      const auto camera_index = static_cast<uint64_t>(
          std::find_if(scene.rig.begin(), scene.rig.end(), [&](const auto& c) { return c.name == view.name; }) -
          scene.rig.begin());
      Rng rng(mix_seed({scene.seed, static_cast<uint64_t>(Stream::kFrame), static_cast<uint64_t>(frame), camera_index}));
      SyntheticPhotometricOptions small = o.photometric();
      small.brightness(small.brightness() * 0.2).contrast(small.contrast() * 0.2).color_temperature(
          small.color_temperature() * 0.2);
      PhotometricDraw ph = draw_photometric(small, rng);
      for (int k = 0; k < 3; ++k) ph.gain[k] *= scene.photometric.gain[k];
      ph.contrast *= scene.photometric.contrast;
      view.image = render_camera(*ground, scene.look, view.camera, out.ego_to_global, ph, rng.next(), settings);
    }
    out.views.push_back(std::move(view));
  }
  return out;
}

}  // namespace flexmap::data::synthetic
