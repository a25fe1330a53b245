// Pins the synthetic world: hashes of a few samples' images and GT of the shipped smoke world, and
// of every file the nuScenes writer writes for a small world. Refactors of the world's code (road
// network, ground texture, renderer, writer) must keep these hashes; a deliberate change of the
// world updates them and says so in its commit.
//
// Two hashes each, so that a failure says which part moved: the content (tokens, timestamps, GT
// points to 1 um; the writer's tables, point clouds and maps) and the pixels (rendered images, the
// writer's JPEG bytes). Where a content pin fails, the GT it hashed is written out in micrometres.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "flexmap/data/synthetic/nuscenes_writer.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "flexmap/experiment/experiment_config.h"
#include "support/catch.h"
#include "support/fixtures.h"
#include "support/synthetic_test_support.h"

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

struct SampleHash {
  uint64_t content, pixels;
  std::string gt;  // the GT as text, one element a line (what a content mismatch is read from)
};

// GT points to 1 um (the hash then holds across compilers' last-bit differences in the arc-length
// resampling); images bit for bit.
SampleHash sample_hash(const SyntheticDataset& ds, int64_t index) {
  Fnv content, pixels;
  std::string gt;
  const auto s = ds.sample(index);
  content.bytes(s.token.data(), s.token.size());
  content.value(s.timestamp);
  for (const auto& v : s.views) {
    content.bytes(v.name.data(), v.name.size());
    REQUIRE(v.image.isContinuous());
    content.value(v.image.rows);
    content.value(v.image.cols);
    pixels.bytes(v.image.data, v.image.total() * v.image.elemSize());
    for (const auto& e : v.gt) {
      content.value(e.cls);
      gt += v.name + " class " + std::to_string(e.cls) + ":";
      for (const auto& p : e.points) {
        content.value(std::llround(p.x() * 1e6));
        content.value(std::llround(p.y() * 1e6));
        gt += " " + std::to_string(std::llround(p.x() * 1e6)) + "," + std::to_string(std::llround(p.y() * 1e6));
      }
      gt += "\n";
    }
  }
  return {content.h, pixels.h, gt};
}

}  // namespace

TEST_CASE("the shipped smoke world is pinned: images and GT of four samples", "[data][synthetic][pin]") {
  const auto options =
      flexmap::experiment::load_experiment_config(flexmap::testing::project_dir() + "/configs/smoke.yaml").options;
  const SyntheticDataset train(options.data(), Split::kTrain), val(options.data(), Split::kVal);
  const std::vector<SampleHash> got = {sample_hash(train, 0), sample_hash(train, 1), sample_hash(train, 977),
                                       sample_hash(val, 5)};
  const std::vector<uint64_t> content = {3242198265501709871ull, 2995644747484271525ull, 11712203131878487588ull,
                                         669875268646673130ull};
  const std::vector<uint64_t> pixels = {14049829925814607663ull, 1099923946728173066ull, 4035653228691587193ull,
                                        11193373714373191676ull};
  const std::string dir = flexmap::testing::temp_dir("world_pin_gt");
  for (size_t i = 0; i < got.size(); ++i) {
    // The GT in micrometres, to compare with a platform where the pin holds.
    const std::string file = dir + "/sample_" + std::to_string(i) + ".txt";
    std::ofstream(file) << got[i].gt;
    INFO("sample " << i << ": content " << got[i].content << "ull, pixels " << got[i].pixels << "ull; GT in " << file);
    CHECK(got[i].content == content[i]);
    CHECK(got[i].pixels == pixels[i]);
  }
  bool same = true;
  for (size_t i = 0; i < got.size(); ++i) same = same && got[i].content == content[i];
  if (same) std::filesystem::remove_all(dir);  // kept where a pin failed
}

TEST_CASE("the nuScenes writer's files are pinned for a small world", "[data][synthetic][pin]") {
  constexpr int64_t kMaskPixels = 1199585;  // drivable pixels of the two scenes' masks
  namespace fs = std::filesystem;
  auto o = flexmap::testing::small_synthetic_options(5);
  o.synthetic().num_train_samples(3).num_val_samples(2).frames_per_scene(3);
  const std::string root = flexmap::testing::temp_dir("world_pin_nuscenes");
  NuscenesWriteSettings w;
  w.root = root;
  w.show_progress = false;
  write_nuscenes(o, w);
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), root));
  }
  std::sort(files.begin(), files.end());
  // Every file's name and the non-image files' bytes; the JPEGs' bytes. The drivable-area masks
  // (PNG) are counted, not hashed: OpenCV's polygon fill differs between releases by a few edge
  // pixels (4.6 against 4.10, on the smoke world's first two scenes: 180 and 56 of 12.5 M and 13.6 M).
  Fnv content, pixels;
  int64_t jpegs = 0, mask_pixels = 0;
  for (const auto& rel : files) {
    const std::string name = rel.generic_string();
    content.bytes(name.data(), name.size());
    if (rel.extension() == ".png") {
      const cv::Mat mask = cv::imread((fs::path(root) / rel).string(), cv::IMREAD_GRAYSCALE);
      REQUIRE(!mask.empty());
      mask_pixels += cv::countNonZero(mask);
      continue;
    }
    std::ifstream in(fs::path(root) / rel, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const bool jpeg = rel.extension() == ".jpg";
    jpegs += jpeg;
    (jpeg ? pixels : content).bytes(bytes.data(), bytes.size());
  }
  INFO(files.size() << " files (" << jpegs << " JPEG), content " << content.h << "ull, pixels " << pixels.h
                    << "ull, drivable mask pixels " << mask_pixels);
  CHECK(std::abs(mask_pixels - kMaskPixels) <= kMaskPixels / 200);  // within 0.5 % (4.10 against 4.6: up to 0.08 %)
  CHECK(files.size() == 195u);  // images, LiDAR and radar clouds per sample, the sweeps between, tables, maps
  CHECK(jpegs == 120);          // 5 samples x 6 cameras, and 3 x 6 x 5 camera sweeps
  CHECK(content.h == 11126052723668762317ull);
  CHECK(pixels.h == 7112925842034407275ull);
  fs::remove_all(root);
}
