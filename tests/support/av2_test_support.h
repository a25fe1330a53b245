#pragma once
// The synthetic world written in Argoverse 2 layout, and data options that read it back, for the
// AV2 reader's tests.
#include <filesystem>
#include <string>

#include "flexmap/data/data_options.h"
#include "flexmap/data/synthetic/av2_writer.h"
#include "support/fixtures.h"
#include "support/synthetic_test_support.h"

namespace flexmap::testing {

// The world of the reader tests: the AV2 ring, 2 train logs of 4 frames, 1 val log of 4.
inline data::DataOptions av2_world_options() {
  auto o = small_synthetic_options(13);
  o.synthetic().rig("av2_7").num_train_samples(8).num_val_samples(4).frames_per_scene(4);
  o.camera_configs({{"front", {"ring_front_center"}},
                    {"rear", {"ring_rear_left", "ring_rear_right"}},
                    {"full",
                     {"ring_front_center", "ring_front_left", "ring_front_right", "ring_rear_left", "ring_rear_right",
                      "ring_side_left", "ring_side_right"}}});
  return o;
}

// Writes the world to <temp>/<name> with images at data.image_size x scale; returns the folder.
inline std::string write_av2_copy(const std::string& name, const data::DataOptions& world, int64_t scale = 8) {
  data::synthetic::Av2WriteOptions w;
  w.root = temp_dir(name);
  w.show_progress = false;
  w.image_scale = scale;
  data::synthetic::write_av2(world, w);
  return w.root;
}

// The copy the tests of one binary share, written once.
inline const std::string& shared_av2_copy() {
  static const std::string root = write_av2_copy("av2_copy", av2_world_options());
  return root;
}

// A fresh copy of the shared copy in <temp>/<name>, for one mutation.
inline std::string fresh_av2_copy(const std::string& name) {
  const std::string dir = temp_dir(name);
  std::filesystem::copy(shared_av2_copy(), dir, std::filesystem::copy_options::recursive);
  return dir;
}

// Data options that read the copy at `root`: every sweep in both splits, no excluded logs, the
// crop policy (the default; the copy's images have data.image_size's aspect, so nothing is cut).
inline data::DataOptions av2_reader_options(const data::DataOptions& world, const std::string& root) {
  data::DataOptions o = world;
  o.dataset("av2");
  o.av2()
      .root(root)
      .split_file(root + "/splits.json")
      .excluded_logs_file("")
      .val_interval(1)
      .image_policy("crop")
      .cache_dir(root + "/cache");
  return o;
}

}  // namespace flexmap::testing
