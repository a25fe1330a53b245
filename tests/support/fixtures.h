#pragma once
// Where the shared read-only fixtures live: $FLEXMAP_FIXTURES, else ../shared/fixtures beside the
// project root. Tests that need them call fixture_dir() and SKIP-style return when it is empty.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>

namespace flexmap::testing {

inline std::string project_dir() { return FLEXMAP_SOURCE_DIR; }

// The fixtures folder, or "" when it does not exist.
inline std::string fixture_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("FLEXMAP_FIXTURES")) return fs::is_directory(env) ? std::string(env) : "";
  const fs::path dir = fs::path(project_dir()) / ".." / "shared" / "fixtures";
  return fs::is_directory(dir) ? fs::canonical(dir).string() : "";
}

// A fresh empty temp folder for one test.
inline std::string temp_dir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("flexmap_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

}  // namespace flexmap::testing
