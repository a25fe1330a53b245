// Seeded mutation test of the AV2 readers (docs/reliability.md): variants of the fixture log's
// map archive, and of each file of a synthetic log in AV2 layout (the three Feather tables, the
// map archive) read through the whole chain (log reader, index, GT extraction). Each ends in
// success or in a flexmap::Error naming the file: no crash, no hang, no other exception (the
// sanitizer run covers this test). The Arrow reader's own mutants: test_arrow_mutation.cpp.
#include <filesystem>
#include <random>

#include "flexmap/core/error.h"
#include "flexmap/data/av2/av2_dataset.h"
#include "flexmap/data/av2/av2_map_gt.h"
#include "flexmap/data/av2/log_reader.h"
#include "flexmap/data/av2/map_archive.h"
#include "flexmap/io/arrow/arrow_reader.h"
#include "support/av2_test_support.h"
#include "support/catch.h"
#include "support/mutation.h"

using namespace flexmap;
using namespace flexmap::data::av2;
using testing::mutate;
using testing::mutate_binary;
using testing::read_bytes;
using testing::run_variant;
using testing::write_bytes;
namespace fs = std::filesystem;

TEST_CASE("seeded mutations of the fixture's map archive end in success or an error naming it",
          "[data][av2][mutation]") {
  const std::string log = testing::fixture_dir() + "/av2/val/7fab2350-7eaf-3b7e-a39d-6937a4c1bede";
  std::string map_file;
  for (const auto& e : fs::directory_iterator(log + "/map")) {
    if (e.path().filename().string().rfind("log_map_archive_", 0) == 0) map_file = e.path().string();
  }
  const std::string original = read_bytes(map_file);
  const PoseTrack poses = PoseTrack::from_table(io::arrow::read_arrow_file(log + "/city_SE3_egovehicle.feather"));
  const auto pose = poses.at(poses.timestamps()[1000], 0);
  std::mt19937_64 rng(31);
  int ok = 0, refused = 0;
  const int kVariants = 1000;
  for (int i = 0; i < kVariants; ++i) {
    const std::string text = mutate(original, rng);
    const int r = run_variant("archive.json", [&] {
      const Av2Map map = Av2Map::parse(text, "archive.json");
      (void)av2_patch_elements(map, pose, 120.0, "archive.json");
    });
    (r ? ok : refused) += 1;
  }
  INFO("loaded " << ok << ", refused " << refused);
  CHECK(refused > kVariants / 3);
}

TEST_CASE("seeded mutations of an AV2 log's files end in success or an error naming the file",
          "[data][av2][mutation]") {
  const auto world = testing::av2_world_options();
  const std::string root = testing::fresh_av2_copy("av2_log_mutation");
  const auto options = testing::av2_reader_options(world, root);
  const auto index = index_split(options, data::Split::kVal, 1);
  REQUIRE(index.log_dirs.size() == 1);
  const std::string dir = index.log_dirs[0];
  std::vector<std::string> files = {dir + "/calibration/intrinsics.feather",
                                    dir + "/calibration/egovehicle_SE3_sensor.feather",
                                    dir + "/city_SE3_egovehicle.feather", index.map_files[0]};
  std::vector<std::string> originals;
  for (const auto& f : files) originals.push_back(read_bytes(f));
  std::mt19937_64 rng(37);
  int ok = 0, refused = 0;
  const int kVariants = 800;
  for (int i = 0; i < kVariants; ++i) {
    const size_t k = static_cast<size_t>(i) % files.size();
    const std::string name = fs::path(files[k]).filename().string();
    write_bytes(files[k], k == 3 ? mutate(originals[k], rng) : mutate_binary(originals[k], rng, i % 5));
    const int r = run_variant(name, [&] {
      const auto idx = index_split(options, data::Split::kVal, 1);
      // A problem is reported, not thrown: rethrow the first so that its message is checked.
      if (!idx.problems.empty()) throw input_error(idx.problems[0].where, idx.problems[0].what);
      const Av2Map map = Av2Map::load(idx.map_files[0]);
      for (const auto& s : idx.samples) (void)av2_patch_elements(map, s.reference_to_city, 120.0, s.token);
    });
    (r ? ok : refused) += 1;
    write_bytes(files[k], originals[k]);
  }
  INFO("read " << ok << ", refused " << refused);
  CHECK(refused > kVariants / 2);
  fs::remove_all(root);
}
