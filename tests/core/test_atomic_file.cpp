#include <filesystem>
#include <fstream>
#include <sstream>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"
#include "support/catch.h"
#include "support/fixtures.h"

namespace fs = std::filesystem;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
size_t count_files(const std::string& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}
}  // namespace

TEST_CASE("atomic writes replace the file and leave no temp file", "[core][io]") {
  const std::string dir = flexmap::testing::temp_dir("atomic");
  const std::string path = dir + "/nested/out.txt";
  flexmap::write_file_atomic(path, "first");
  CHECK(slurp(path) == "first");
  flexmap::write_file_atomic(path, "second");
  CHECK(slurp(path) == "second");
  CHECK(count_files(dir + "/nested") == 1);
}

TEST_CASE("a failing writer keeps the old file intact", "[core][io]") {
  const std::string dir = flexmap::testing::temp_dir("atomic_fail");
  const std::string path = dir + "/ckpt.bin";
  flexmap::write_file_atomic(path, "good");
  CHECK_THROWS_AS(flexmap::write_file_atomic(path,
                                             [](std::ostream& out) {
                                               out << "partial";
                                               throw flexmap::runtime_error("writer", "simulated failure");
                                             }),
                  flexmap::Error);
  CHECK(slurp(path) == "good");
  CHECK(count_files(dir) == 1);
}

TEST_CASE("an unwritable target is a clear error", "[core][io]") {
  const std::string dir = flexmap::testing::temp_dir("atomic_dir");
  fs::create_directories(dir + "/is_a_dir");
  CHECK_THROWS_WITH(flexmap::write_file_atomic(dir + "/is_a_dir", "x"),
                    Catch::StartsWith(dir + "/is_a_dir: cannot rename temp file into place"));
  CHECK(count_files(dir) == 1);
}
