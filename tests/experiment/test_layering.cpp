// The one-way layers of docs/design.md section 5, checked on the source tree: a file under
// flexmap/<area>/ includes only its own area and the areas before it in the order. The datasets
// under data/ are areas of their own (data/synthetic, ...). An options header (*_options.h) is the
// config schema of its area and may be included from a lower one (data_options.h gathers the
// datasets' options) as long as it includes only core and other options headers. Also: no code
// outside the synthetic world (and its tests) names the synthetic dataset class.
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "support/catch.h"
#include "support/fixtures.h"

namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kOrder = {
    "core",          "io",    "distributed", "geometry",  "data",     "data/synthetic", "data/nuscenes", "data/av2",
    "data/registry", "model", "evaluation",  "inference", "training", "deploy",         "experiment"};

// The area of a path under flexmap/: its first folder, or the first two for the datasets under data/.
std::string area_of(const std::string& rel_to_flexmap) {
  const auto slash = rel_to_flexmap.find('/');
  const std::string first = rel_to_flexmap.substr(0, slash);
  if (first == "data" && slash != std::string::npos) {
    const auto next = rel_to_flexmap.find('/', slash + 1);
    if (next != std::string::npos) return rel_to_flexmap.substr(0, next);
  }
  return first;
}

bool is_options_header(const std::string& path) {
  const std::string suffix = "_options.h";
  return path.size() > suffix.size() && path.compare(path.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::vector<fs::path> sources(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const auto ext = e.path().extension();
    if (e.is_regular_file() && (ext == ".h" || ext == ".cpp")) out.push_back(e.path());
  }
  return out;
}

// "<file>:<line>: <message>" for every include of `path` that runs back up the order.
std::vector<std::string> upward_includes(const fs::path& root, const fs::path& path) {
  std::map<std::string, size_t> rank;
  for (size_t i = 0; i < kOrder.size(); ++i) rank[kOrder[i]] = i;
  const std::string rel = fs::relative(path, root).generic_string();
  const std::string area = area_of(fs::relative(path, root / "flexmap").generic_string());
  std::vector<std::string> out;
  if (rank.count(area) == 0) return {rel + ": area '" + area + "' is not in the layer order"};
  const bool options = is_options_header(rel);
  static const std::regex include(R"re(^\s*#\s*include\s+"flexmap/([a-z_0-9/]+\.h)")re");
  std::ifstream in(path);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::smatch m;
    if (!std::regex_search(line, m, include)) continue;
    const std::string header = m[1];
    const std::string target = area_of(header);
    const std::string where = rel + ":" + std::to_string(number) + ": ";
    if (options && is_options_header(header) && rank.count(target) != 0) continue;  // schema gathers schema
    if (options && target != "core" && rank.count(target) != 0 && rank[target] <= rank[area]) {
      out.push_back(where + "options header includes " + header + " (only core and options headers)");
      continue;
    }
    if (rank.count(target) == 0 || rank[target] > rank[area]) out.push_back(where + area + " includes " + target);
  }
  return out;
}

}  // namespace

TEST_CASE("includes follow the layer order core -> ... -> experiment", "[experiment][layers]") {
  const fs::path root = flexmap::testing::project_dir();
  std::vector<std::string> problems;
  size_t files = 0;
  for (const auto& path : sources(root / "flexmap")) {
    ++files;
    for (auto& p : upward_includes(root, path)) problems.push_back(std::move(p));
  }
  for (const auto& p : problems) UNSCOPED_INFO(p);
  CHECK(files > 100);
  CHECK(problems.empty());
}

TEST_CASE("the layer check finds an upward include", "[experiment][layers]") {
  const fs::path root = flexmap::testing::temp_dir("layering");
  fs::create_directories(root / "flexmap" / "geometry");
  std::ofstream(root / "flexmap" / "geometry" / "bad.h") << "#pragma once\n#include \"flexmap/core/error.h\"\n"
                                                         << "#include \"flexmap/training/trainer.h\"\n";
  const auto problems = upward_includes(root, root / "flexmap" / "geometry" / "bad.h");
  REQUIRE(problems.size() == 1);
  CHECK(problems[0] == "flexmap/geometry/bad.h:3: geometry includes training");
  // The datasets are areas above the data core; options headers may gather the datasets' options.
  fs::create_directories(root / "flexmap" / "data" / "nuscenes");
  std::ofstream(root / "flexmap" / "data" / "bad.cpp") << "#include \"flexmap/data/nuscenes/tables.h\"\n";
  CHECK(upward_includes(root, root / "flexmap" / "data" / "bad.cpp") ==
        std::vector<std::string>{"flexmap/data/bad.cpp:1: data includes data/nuscenes"});
  std::ofstream(root / "flexmap" / "data" / "data_options.h")
      << "#include \"flexmap/data/nuscenes/nuscenes_options.h\"\n#include \"flexmap/core/config_fields.h\"\n"
      << "#include \"flexmap/geometry/polyline.h\"\n";
  CHECK(upward_includes(root, root / "flexmap" / "data" / "data_options.h") ==
        std::vector<std::string>{"flexmap/data/data_options.h:3: options header includes geometry/polyline.h (only "
                                 "core and options headers)"});
  std::ofstream(root / "flexmap" / "data" / "nuscenes" / "tables.cpp") << "#include \"flexmap/data/dataset.h\"\n"
                                                                       << "#include \"flexmap/data/av2/av2_gt.h\"\n";
  CHECK(upward_includes(root, root / "flexmap" / "data" / "nuscenes" / "tables.cpp") ==
        std::vector<std::string>{"flexmap/data/nuscenes/tables.cpp:2: data/nuscenes includes data/av2"});
  fs::remove_all(root);
}

TEST_CASE("only the synthetic world names its dataset class", "[experiment][layers]") {
  const fs::path root = flexmap::testing::project_dir();
  std::vector<std::string> problems;
  for (const char* folder : {"flexmap", "apps", "bench", "tests"}) {
    for (const auto& path : sources(root / folder)) {
      const std::string rel = fs::relative(path, root).generic_string();
      if (rel.rfind("flexmap/data/synthetic/", 0) == 0 || rel.rfind("tests/data/", 0) == 0 ||
          rel == "tests/experiment/test_layering.cpp") {
        continue;
      }
      std::ifstream in(path);
      std::string line;
      for (int number = 1; std::getline(in, line); ++number) {
        if (line.find("SyntheticDataset") != std::string::npos) problems.push_back(rel + ":" + std::to_string(number));
      }
    }
  }
  for (const auto& p : problems) UNSCOPED_INFO(p);
  CHECK(problems.empty());
}
