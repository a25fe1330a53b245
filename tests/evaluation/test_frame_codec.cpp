#include <random>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/frame_codec.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"

using namespace flexmap;
using namespace flexmap::evaluation;

namespace {

bool same(const geometry::Rigid3& a, const geometry::Rigid3& b) {
  return a.rotation == b.rotation && a.translation == b.translation;
}

}  // namespace

TEST_CASE("frames round-trip through bytes bit for bit, metadata included", "[evaluation][frame_codec]") {
  const auto file = testing::random_file(3, 60, 6, 12, FileKind::kPredictions);
  const auto back = decode_frames(encode_frames(file.frames), "test");
  REQUIRE(back.size() == file.frames.size());
  int with_camera = 0;
  for (size_t i = 0; i < back.size(); ++i) {
    const auto &a = file.frames[i], &b = back[i];
    CHECK(a.sample == b.sample);
    CHECK(a.view == b.view);
    REQUIRE(a.elements.size() == b.elements.size());
    for (size_t k = 0; k < a.elements.size(); ++k) {
      CHECK(a.elements[k].cls == b.elements[k].cls);
      CHECK(a.elements[k].score == b.elements[k].score);
      CHECK(a.elements[k].points == b.elements[k].points);
    }
    REQUIRE(a.camera.has_value() == b.camera.has_value());
    if (a.camera) {
      ++with_camera;
      CHECK(a.camera->name == b.camera->name);
      CHECK(a.camera->intrinsics.fx == b.camera->intrinsics.fx);
      CHECK(a.camera->intrinsics.cy == b.camera->intrinsics.cy);
      CHECK(a.camera->intrinsics.height == b.camera->intrinsics.height);
      CHECK(same(a.camera->cam_to_ego, b.camera->cam_to_ego));
    }
    REQUIRE(a.ego_pose.has_value() == b.ego_pose.has_value());
    if (a.ego_pose) CHECK(same(*a.ego_pose, *b.ego_pose));
    CHECK(a.scene == b.scene);
    CHECK(a.timestamp == b.timestamp);
    CHECK(a.image == b.image);
  }
  CHECK(with_camera == 30);
  CHECK(decode_frames(encode_frames({}), "test").empty());
}

TEST_CASE("damaged frame bytes are an error naming the source", "[evaluation][frame_codec]") {
  const auto bytes = encode_frames(testing::random_file(4, 12, 4, 6, FileKind::kGroundTruth).frames);
  // Every truncation fails; seeded random damage either decodes or fails with the source named.
  for (size_t n = 0; n < bytes.size(); n += 7) {
    CHECK_THROWS_WITH(decode_frames(bytes.substr(0, n), "rank 1's front predictions"),
                      Catch::StartsWith("rank 1's front predictions: malformed frame bytes at offset"));
  }
  std::mt19937 rng(7);
  int refused = 0;
  for (int v = 0; v < 2000; ++v) {
    std::string d = bytes;
    for (int k = 0; k < 3; ++k) d[rng() % d.size()] = static_cast<char>(rng());
    try {
      decode_frames(d, "src");
    } catch (const Error& e) {
      CHECK_THAT(e.what(), Catch::StartsWith("src: malformed frame bytes"));
      ++refused;
    }
  }
  CHECK(refused > 0);
  CHECK_THROWS_WITH(decode_frames(bytes + "x", "src"), Catch::Contains("bytes after the last frame"));
}
