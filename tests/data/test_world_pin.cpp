// Pins the synthetic world: hashes of a few samples' images and GT of the shipped smoke world, and
// of every file the nuScenes writer writes for a small world. Refactors of the world's code (road
// network, ground texture, renderer, writer) must keep these hashes; a deliberate change of the
// world updates them and says so in its commit.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "flexmap/app/experiment_config.h"
#include "flexmap/data/synthetic/nuscenes_writer.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "support/catch.h"
#include "support/fixtures.h"
#include "synthetic_test_support.h"

using namespace flexmap::data;
using namespace flexmap::data::synthetic;

namespace {

struct Fnv {  // FNV-1a, 64 bit
  uint64_t h = 1469598103934665603ull;
  void bytes(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  void value(int64_t v) { bytes(&v, sizeof v); }
};

// Images bit for bit; GT points to 1 um (the hash then holds across compilers' last-bit
// differences in the arc-length resampling).
uint64_t sample_hash(const SyntheticDataset& ds, int64_t index) {
  Fnv f;
  const auto s = ds.sample(index);
  f.bytes(s.token.data(), s.token.size());
  f.value(s.timestamp);
  for (const auto& v : s.views) {
    f.bytes(v.name.data(), v.name.size());
    REQUIRE(v.image.isContinuous());
    f.bytes(v.image.data, v.image.total() * v.image.elemSize());
    for (const auto& e : v.gt) {
      f.value(e.cls);
      for (const auto& p : e.points) {
        f.value(std::llround(p.x() * 1e6));
        f.value(std::llround(p.y() * 1e6));
      }
    }
  }
  return f.h;
}

}  // namespace

TEST_CASE("the shipped smoke world is pinned: images and GT of four samples", "[data][synthetic][pin]") {
  const auto options = flexmap::load_experiment_config(flexmap::testing::project_dir() + "/configs/smoke.yaml").options;
  const SyntheticDataset train(options.data(), Split::kTrain), val(options.data(), Split::kVal);
  const std::vector<uint64_t> got = {sample_hash(train, 0), sample_hash(train, 1), sample_hash(train, 977),
                                     sample_hash(val, 5)};
  const std::vector<uint64_t> want = {5862202223341584716ull, 4316186976570422822ull, 2375113289699060586ull,
                                      14329453009899263371ull};
  for (size_t i = 0; i < got.size(); ++i) {
    INFO("sample " << i << ": hash " << got[i] << "ull");
    CHECK(got[i] == want[i]);
  }
}

TEST_CASE("the nuScenes writer's files are pinned for a small world", "[data][synthetic][pin]") {
  namespace fs = std::filesystem;
  auto o = flexmap::testing::small_synthetic_options(5);
  o.synthetic().num_train_samples(3).num_val_samples(2).frames_per_scene(3);
  const std::string root = flexmap::testing::temp_dir("world_pin_nuscenes");
  NuscenesWriteOptions w;
  w.root = root;
  w.show_progress = false;
  write_nuscenes(o, w);
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), root));
  }
  std::sort(files.begin(), files.end());
  Fnv f;
  for (const auto& rel : files) {
    const std::string name = rel.generic_string();
    std::ifstream in(fs::path(root) / rel, std::ios::binary);
    const std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    f.bytes(name.data(), name.size());
    f.bytes(content.data(), content.size());
  }
  INFO(files.size() << " files, hash " << f.h << "ull");
  CHECK(files.size() == 53u);  // 1600 x 900 images and a LIDAR_TOP point cloud per sample since the reader landed
  CHECK(f.h == 11339356226125277432ull);
  fs::remove_all(root);
}
