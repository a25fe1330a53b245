#pragma once
// The synthetic world written in nuScenes format, and data options that read it back, for the
// nuScenes reader's tests.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "flexmap/data/data_options.h"
#include "flexmap/data/synthetic/nuscenes_writer.h"
#include "flexmap/geometry/polyline.h"
#include "support/fixtures.h"
#include "support/synthetic_test_support.h"

namespace flexmap::testing {

// The world of the reader tests: 2 train scenes of 3 frames, 1 val scene of 3.
inline data::DataOptions nuscenes_world_options() {
  auto o = small_synthetic_options(11);
  o.synthetic().num_train_samples(6).num_val_samples(3).frames_per_scene(3);
  return o;
}

// Writes the world to <temp>/<name> at width x height; returns the folder.
inline std::string write_nuscenes_copy(const std::string& name, const data::DataOptions& world, int64_t width = 1600,
                                       int64_t height = 900) {
  data::synthetic::NuscenesWriteSettings w;
  w.root = temp_dir(name);
  w.show_progress = false;
  w.image_width = width;
  w.image_height = height;
  data::synthetic::write_nuscenes(world, w);
  return w.root;
}

// The small copy (56 x 32 images) that the tests of one binary share, written once.
inline const std::string& shared_small_copy() {
  static const std::string root = write_nuscenes_copy("nuscenes_small", nuscenes_world_options(), 56, 32);
  return root;
}

// A fresh copy of the shared small copy in <temp>/<name>, for one mutation.
inline std::string fresh_copy(const std::string& name) {
  const std::string dir = temp_dir(name);
  std::filesystem::copy(shared_small_copy(), dir, std::filesystem::copy_options::recursive);
  return dir;
}

// Data options that read the copy at `root` (same image size and GT settings as `world`).
inline data::DataOptions nuscenes_reader_options(const data::DataOptions& world, const std::string& root) {
  data::DataOptions o = world;
  o.dataset("nuscenes");
  o.nuscenes()
      .root(root)
      .version("v1.0-synthetic")
      .split_file(root + "/splits.json")
      .train_split("train")
      .val_split("val")
      .cache_dir(root + "/cache");
  return o;
}

inline nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}
inline void write_json_file(const std::string& path, const nlohmann::json& j) { std::ofstream(path) << j.dump(1); }

// Largest distance from a point of `a` to the polyline `b` (m).
inline double directed_distance(const geometry::Polyline& a, const geometry::Polyline& b) {
  double worst = 0;
  for (const auto& p : a) {
    double best = 1e300;
    for (size_t i = 0; i + 1 < b.size(); ++i) {
      const Eigen::Vector2d d = b[i + 1] - b[i];
      const double len2 = d.squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - b[i]).dot(d) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, (b[i] + t * d - p).norm());
    }
    if (b.size() == 1) best = (b[0] - p).norm();
    worst = std::max(worst, best);
  }
  return worst;
}
// Symmetric point-to-polyline (Hausdorff) distance between two polylines (m).
inline double polyline_distance(const geometry::Polyline& a, const geometry::Polyline& b) {
  return std::max(directed_distance(a, b), directed_distance(b, a));
}

}  // namespace flexmap::testing
