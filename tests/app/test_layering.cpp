// The one-way layers of docs/design.md section 5, checked on the source tree: a file under
// flexmap/<area>/ includes only its own area and the areas before it in the order. Also: no code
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

const std::vector<std::string> kOrder = {"core", "distributed", "geometry", "data",   "model",
                                         "eval", "inference",   "train",    "export", "app"};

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
  const std::string area = fs::relative(path, root / "flexmap").begin()->string();
  std::vector<std::string> out;
  if (rank.count(area) == 0) return {rel + ": area '" + area + "' is not in the layer order"};
  static const std::regex include(R"(^\s*#\s*include\s+"flexmap/([a-z_]+)/)");
  std::ifstream in(path);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::smatch m;
    if (!std::regex_search(line, m, include)) continue;
    const std::string target = m[1];
    if (rank.count(target) == 0 || rank[target] > rank[area]) {
      out.push_back(rel + ":" + std::to_string(number) + ": " + area + " includes " + target);
    }
  }
  return out;
}

}  // namespace

TEST_CASE("includes follow the layer order core -> ... -> app", "[app][layers]") {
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

TEST_CASE("the layer check finds an upward include", "[app][layers]") {
  const fs::path root = flexmap::testing::temp_dir("layering");
  fs::create_directories(root / "flexmap" / "geometry");
  std::ofstream(root / "flexmap" / "geometry" / "bad.h") << "#pragma once\n#include \"flexmap/core/error.h\"\n"
                                                         << "#include \"flexmap/train/trainer.h\"\n";
  const auto problems = upward_includes(root, root / "flexmap" / "geometry" / "bad.h");
  REQUIRE(problems.size() == 1);
  CHECK(problems[0] == "flexmap/geometry/bad.h:3: geometry includes train");
  fs::remove_all(root);
}

TEST_CASE("only the synthetic world names its dataset class", "[app][layers]") {
  const fs::path root = flexmap::testing::project_dir();
  std::vector<std::string> problems;
  for (const char* folder : {"flexmap", "apps", "bench", "tests"}) {
    for (const auto& path : sources(root / folder)) {
      const std::string rel = fs::relative(path, root).generic_string();
      if (rel.rfind("flexmap/data/synthetic/", 0) == 0 || rel.rfind("tests/data/", 0) == 0 ||
          rel == "tests/app/test_layering.cpp") {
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
