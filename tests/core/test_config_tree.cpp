#include <fstream>

#include "flexmap/core/config_tree.h"
#include "flexmap/core/error.h"
#include "support/catch.h"
#include "support/fixtures.h"

using flexmap::config::ConfigTree;

namespace {

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// A three-file chain: leaf.yaml -> mid.yaml -> {base_a.yaml, sub/base_b.yaml}.
std::string make_chain() {
  const std::string dir = flexmap::testing::temp_dir("config_tree");
  std::filesystem::create_directories(dir + "/sub");
  write(dir + "/base_a.yaml",
        "model:\n  decoder: {num_layers: 6, num_points: 20}\n  layers: [1, 2, 3]\n  name: a\n"
        "data: {camera_configs: {front: [F], back: [B]}}\n");
  write(dir + "/sub/base_b.yaml", "model:\n  decoder: {num_heads: 8}\n  name: b\n");
  write(dir + "/mid.yaml", "_base_: [base_a.yaml, sub/base_b.yaml]\nmodel:\n  decoder: {num_points: 10}\n");
  write(dir + "/leaf.yaml",
        "_base_: mid.yaml\nmodel:\n  layers: [7]\n  decoder: {num_layers: 2}\n"
        "data:\n  camera_configs: {_delete_: true, all: [F, B]}\n");
  return dir;
}

}  // namespace

TEST_CASE("two-level inheritance merges maps and replaces lists", "[core][config]") {
  const std::string dir = make_chain();
  const auto tree = ConfigTree::load_file(dir + "/leaf.yaml");
  const auto& root = tree.root();
  CHECK(root["model"]["decoder"]["num_layers"].as<int>() == 2);   // leaf wins
  CHECK(root["model"]["decoder"]["num_points"].as<int>() == 10);  // mid wins over base_a
  CHECK(root["model"]["decoder"]["num_heads"].as<int>() == 8);    // from base_b, kept
  CHECK(root["model"]["name"].as<std::string>() == "b");          // later base wins
  REQUIRE(root["model"]["layers"].size() == 1);                   // lists replace, never append
  CHECK(root["model"]["layers"][0].as<int>() == 7);
  CHECK_FALSE(root["_base_"]);
  // _delete_ replaces the inherited map instead of merging into it.
  CHECK(root["data"]["camera_configs"].size() == 1);
  CHECK(root["data"]["camera_configs"]["all"].size() == 2);
  CHECK_FALSE(root["data"]["camera_configs"]["_delete_"]);
}

TEST_CASE("every key remembers the file that set it", "[core][config]") {
  const std::string dir = make_chain();
  const auto tree = ConfigTree::load_file(dir + "/leaf.yaml");
  CHECK(tree.source_of("model.decoder.num_layers") == dir + "/leaf.yaml");
  CHECK(tree.source_of("model.decoder.num_points") == dir + "/mid.yaml");
  CHECK(tree.source_of("model.decoder.num_heads") == dir + "/sub/base_b.yaml");
  CHECK(tree.source_of("model.name") == dir + "/sub/base_b.yaml");
  CHECK(tree.main_source() == dir + "/leaf.yaml");
}

TEST_CASE("null removes an inherited key", "[core][config]") {
  const std::string dir = flexmap::testing::temp_dir("config_null");
  write(dir + "/base.yaml", "a: {b: 1, c: 2}\n");
  write(dir + "/top.yaml", "_base_: base.yaml\na: {b: ~}\n");
  const auto tree = ConfigTree::load_file(dir + "/top.yaml");
  CHECK_FALSE(tree.root()["a"]["b"]);
  CHECK(tree.root()["a"]["c"].as<int>() == 2);
}

TEST_CASE("overrides set typed values and nest keys", "[core][config]") {
  auto tree = ConfigTree::from_string("model: {decoder: {num_layers: 6}, flag: false}\n", "inline.yaml");
  tree.apply_overrides({"model.decoder.num_layers=2", "model.flag=true", "model.lr=1e-4", "model.name=tiny",
                        "model.layers=[4, 11]", "new.section.key=3"});
  const auto& root = tree.root();
  CHECK(root["model"]["decoder"]["num_layers"].Scalar() == "2");
  CHECK(root["model"]["flag"].Scalar() == "true");
  CHECK(root["model"]["lr"].Scalar() == "1e-4");
  CHECK(root["model"]["name"].Scalar() == "tiny");
  REQUIRE(root["model"]["layers"].IsSequence());
  CHECK(root["model"]["layers"][1].as<int>() == 11);
  CHECK(root["new"]["section"]["key"].as<int>() == 3);
  CHECK(tree.source_of("model.decoder.num_layers") == "--set model.decoder.num_layers=2");
  CHECK(tree.source_of("new.section") == "--set new.section.key=3");
  CHECK(tree.source_of("model.decoder") == "inline.yaml");
}

TEST_CASE("config file errors name the file", "[core][config]") {
  const std::string dir = flexmap::testing::temp_dir("config_errors");
  SECTION("missing file") {
    CHECK_THROWS_WITH(ConfigTree::load_file(dir + "/nope.yaml"), dir + "/nope.yaml: cannot open config file");
  }
  SECTION("missing base names the including file") {
    write(dir + "/top.yaml", "_base_: gone.yaml\n");
    CHECK_THROWS_WITH(ConfigTree::load_file(dir + "/top.yaml"),
                      dir + "/gone.yaml: cannot open config file (listed in _base_ of " + dir + "/top.yaml)");
  }
  SECTION("syntax error has a line number") {
    write(dir + "/bad.yaml", "a: 1\nb: [1, 2\n");
    CHECK_THROWS_WITH(ConfigTree::load_file(dir + "/bad.yaml"),
                      Catch::StartsWith(dir + "/bad.yaml: YAML syntax error at line"));
  }
  SECTION("top level must be a map") {
    write(dir + "/list.yaml", "- 1\n- 2\n");
    CHECK_THROWS_WITH(ConfigTree::load_file(dir + "/list.yaml"),
                      dir + "/list.yaml: a config file must be a YAML map at the top level");
  }
  SECTION("cycles are detected") {
    write(dir + "/x.yaml", "_base_: y.yaml\n");
    write(dir + "/y.yaml", "_base_: x.yaml\n");
    CHECK_THROWS_WITH(ConfigTree::load_file(dir + "/x.yaml"), Catch::Contains("_base_ cycle"));
  }
  SECTION("bad _base_ type") {
    write(dir + "/b.yaml", "_base_: {a: 1}\n");
    CHECK_THROWS_WITH(ConfigTree::load_file(dir + "/b.yaml"),
                      dir + "/b.yaml: _base_: must be a file name or a list of file names");
  }
}

TEST_CASE("configs far larger than a config are refused before the merge", "[core][config]") {
  const std::string dir = flexmap::testing::temp_dir("config_limits");
  // "Billion laughs": 9 levels of 10 aliases each expand to 10^9 nodes; a few hundred bytes.
  std::string bomb = "l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int level = 1; level < 10; ++level) {
    bomb += "l" + std::to_string(level) + ": &l" + std::to_string(level) + " [";
    for (int k = 0; k < 10; ++k) bomb += (k ? ", *l" : "*l") + std::to_string(level - 1);
    bomb += "]\n";
  }
  write(dir + "/bomb.yaml", bomb);
  CHECK_THROWS_WITH(ConfigTree::load_file(dir + "/bomb.yaml"),
                    dir +
                        "/bomb.yaml: more than 100000 YAML nodes (with aliases expanded): far larger than a config, "
                        "refused");
  // A few aliases are fine.
  write(dir + "/alias.yaml", "a: &cams [CAM_FRONT, CAM_BACK]\nb: *cams\n");
  CHECK(ConfigTree::load_file(dir + "/alias.yaml").root()["b"].size() == 2);
  // A file over 1 MiB (a dataset file passed as --config, say) is not read.
  write(dir + "/huge.yaml", "a: \"" + std::string((size_t{1} << 20) + 10, 'x') + "\"\n");
  CHECK_THROWS_WITH(ConfigTree::load_file(dir + "/huge.yaml"),
                    dir + "/huge.yaml: config file of 1048592 bytes, more than the 1 MiB limit: not a config, refused");
}

TEST_CASE("malformed overrides are errors", "[core][config]") {
  auto tree = ConfigTree::from_string("a: {b: 1}\nc: 2\n", "x.yaml");
  CHECK_THROWS_WITH(tree.apply_override("a.b"), "--set a.b: an override must look like key.path=value");
  CHECK_THROWS_WITH(tree.apply_override("a.b="), "--set a.b=: a.b: missing value after '='");
  CHECK_THROWS_WITH(tree.apply_override("a..b=1"), "--set a..b=1: a..b: empty component in key path");
  CHECK_THROWS_WITH(tree.apply_override("c.d=1"), "--set c.d=1: c: is not a map, it cannot take key 'd'");
  CHECK_THROWS_WITH(tree.apply_override("a.b=[1"), Catch::StartsWith("--set a.b=[1: YAML syntax error"));
  CHECK_THROWS_AS(tree.apply_override("=3"), flexmap::Error);
}
