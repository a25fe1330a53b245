#include "flexmap/data/synthetic/synthetic_dataset.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "flexmap/core/error.h"
#include "flexmap/core/random.h"
#include "flexmap/data/synthetic/random_streams.h"
#include "flexmap/data/synthetic/rigs.h"
#include "flexmap/data/synthetic/synthetic_factory.h"

namespace flexmap::data::synthetic {

SyntheticDataset::SyntheticDataset(DataOptions options, Split split) : Dataset(std::move(options), split) {
  const auto& o = this->options().synthetic();
  rig_cameras(o);  // validates the rig name / custom cameras
  layout_ =
      SceneLayout::uniform(split == Split::kTrain ? o.num_train_samples() : o.num_val_samples(), o.frames_per_scene());
}

std::vector<std::string> SyntheticDataset::camera_names() const {
  std::vector<std::string> names;
  for (const auto& c : rig_cameras(options().synthetic())) names.push_back(c.name());
  return names;
}

double ground_texel_size(const DataOptions& options) {
  if (options.synthetic().texel_size() > 0) return options.synthetic().texel_size();
  const double width = static_cast<double>(options.image_size()[1]);
  return std::clamp(0.06 * 518.0 / width, 0.04, 0.12);
}

SyntheticScene SyntheticDataset::scene(int64_t scene) const {
  if (scene < 0 || scene >= num_scenes()) {
    throw input_error("synthetic " + std::string(split_name(split())),
                      "scene " + std::to_string(scene) + " out of range [0, " + std::to_string(num_scenes()) + ")");
  }
  const auto& o = options().synthetic();
  SyntheticScene s;
  s.scene = scene;
  s.seed = mix_seed({static_cast<uint64_t>(o.seed()), static_cast<uint64_t>(split()), static_cast<uint64_t>(scene)});
  s.network = generate_road_network(o.world(), mix_seed({s.seed, static_cast<uint64_t>(Stream::kWorld)}),
                                    required_road_length(o));
  s.layers = to_map_layers(s.network);
  Rng traj_rng(mix_seed({s.seed, static_cast<uint64_t>(Stream::kTrajectory)}));
  s.trajectory = draw_trajectory(s.network.roads[0], o, traj_rng);
  Rng rig_rng(mix_seed({s.seed, static_cast<uint64_t>(Stream::kRig)}));
  s.rig = make_scene_rig(o, options().image_size()[0], options().image_size()[1], rig_rng);
  for (const auto& c : rig_cameras(o)) s.fire_offsets.push_back(c.fire_offset_ms() * 1e-3);
  Rng look_rng(mix_seed({s.seed, static_cast<uint64_t>(Stream::kLook)}));
  s.look = draw_scene_look(o, look_rng);
  s.photometric = draw_photometric(o.photometric(), look_rng);
  return s;
}

std::string SyntheticDataset::token(int64_t index) const {
  const std::string seed = std::to_string(options().synthetic().seed());
  return split() == Split::kTrain ? "synth-" + seed + "-" + std::to_string(index)
                                  : "synth-" + seed + "-val-" + std::to_string(index);
}

int64_t SyntheticDataset::timestamp(int64_t scene, int64_t frame) const {
  const double dt = options().synthetic().frame_interval();
  return 1600000000000000LL + static_cast<int64_t>(split()) * 500000000000LL + scene * 1000000000LL +
         static_cast<int64_t>(std::llround(static_cast<double>(frame) * dt * 1e6));
}

geometry::Rigid3 SyntheticDataset::ego_pose(const SyntheticScene& scene, int64_t frame) const {
  return synthetic::ego_pose(scene.network.roads[0], scene.trajectory,
                             static_cast<double>(frame) * options().synthetic().frame_interval());
}

Sample SyntheticDataset::load(int64_t index, const SampleRequest& request) const {
  return sample(scene(index / frames_per_scene()), index % frames_per_scene(), request);
}

Sample SyntheticDataset::sample(const SyntheticScene& scene, int64_t frame, const SampleRequest& request) const {
  const auto& o = options().synthetic();
  const auto& cameras = request.cameras;
  const bool with_images = request.with_images;
  Sample out;
  out.index = scene.scene * frames_per_scene() + frame;
  out.scene = scene.scene;
  out.frame = frame;
  out.scene_name = std::to_string(scene.scene);
  out.token = token(out.index);
  out.timestamp = timestamp(scene.scene, frame);
  out.ego_to_global = ego_pose(scene, frame);

  // The rig cameras asked for, in the order asked for (every name must be a rig camera).
  std::vector<size_t> order;
  for (size_t k = 0; k < scene.rig.size() && cameras.empty(); ++k) order.push_back(k);
  for (const auto& name : cameras) {
    auto it = std::find_if(scene.rig.begin(), scene.rig.end(), [&](const auto& c) { return c.name == name; });
    if (it == scene.rig.end())
      throw input_error(out.token, "camera '" + name + "' is not in the rig '" + o.rig() + "'");
    order.push_back(static_cast<size_t>(it - scene.rig.begin()));
  }
  // Each camera as it fired: from the ego pose at its own moment, expressed in the sample's frame.
  std::vector<geometry::CameraModel> selected;
  std::vector<geometry::Rigid3> fired_from;  // the ego pose each camera fired from
  const geometry::Rigid3 global_to_ego = out.ego_to_global.inverse();
  for (const size_t k : order) {
    const geometry::Rigid3 pose = synthetic::ego_pose(
        scene.network.roads[0], scene.trajectory,
        static_cast<double>(frame) * options().synthetic().frame_interval() + scene.fire_offsets[k]);
    geometry::CameraModel fired = scene.rig[k];
    fired.cam_to_ego = global_to_ego * pose * scene.rig[k].cam_to_ego;
    selected.push_back(fired);
    fired_from.push_back(pose);
  }
  const int64_t p = request.num_points > 0 ? request.num_points : options().gt().num_points();
  auto gt = geometry::build_views_gt(scene.layers, out.ego_to_global, selected, options().gt(), p, out.token);

  std::optional<GroundTexture> ground;
  if (with_images) {
    Eigen::Vector2d lo, hi;
    visible_ground_box(selected, out.ego_to_global, o.render_distance(), 3.0, lo, hi);
    ground.emplace(scene.network, scene.look, lo, hi, texel_size());
  }
  RenderSettings settings;
  settings.render_distance = o.render_distance();
  for (size_t v = 0; v < selected.size(); ++v) {
    CameraView view;
    view.name = selected[v].name;
    view.camera = selected[v];
    view.ego_to_global = fired_from[v];
    view.gt = std::move(gt[v]);
    if (with_images) {
      // Per image: a small exposure / white-balance change around the scene's, and fresh noise.
      const auto camera_index = static_cast<uint64_t>(order[v]);  // the camera's place in the rig
      Rng rng(
          mix_seed({scene.seed, static_cast<uint64_t>(Stream::kFrame), static_cast<uint64_t>(frame), camera_index}));
      SyntheticPhotometricOptions small = o.photometric();
      small.brightness(small.brightness() * 0.2)
          .contrast(small.contrast() * 0.2)
          .color_temperature(small.color_temperature() * 0.2);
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

namespace flexmap::data::synthetic {

std::shared_ptr<const Dataset> make_synthetic_dataset(const DataOptions& options, Split split) {
  return std::make_shared<const SyntheticDataset>(options, split);
}

}  // namespace flexmap::data::synthetic
