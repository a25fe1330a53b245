// One run per work dir: a second lock on a held folder fails naming the holder; a lock file left by
// a dead process is taken over; an ended run frees the folder.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "flexmap/core/error.h"
#include "flexmap/core/work_dir_lock.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;

TEST_CASE("a work dir is locked by one run at a time", "[core]") {
  const std::string dir = testing::temp_dir("work_dir_lock");
  {
    const WorkDirLock first(dir + "/run", "flexmap_train");
    // flock belongs to an open file, so a second lock in this process conflicts like another run.
    CHECK_THROWS_WITH(WorkDirLock(dir + "/run", "flexmap_train"),
                      Catch::Contains(dir + "/run: in use by another run (pid " + std::to_string(::getpid())) &&
                          Catch::Contains("app flexmap_train") && Catch::Contains("choose another --work-dir"));
  }
  // Released with its owner: the next run takes it, and finds no record of the one that ended.
  { const WorkDirLock again(dir + "/run", "flexmap_train"); }
  // A record without a holder (its process was killed): taken over.
  std::ofstream(dir + "/run/.lock") << "pid 999999\napp flexmap_train\n";
  {
    const WorkDirLock taken(dir + "/run", "flexmap_train");
    std::ifstream in(dir + "/run/.lock");
    std::string first_line;
    std::getline(in, first_line);
    CHECK(first_line == "pid " + std::to_string(::getpid()));
  }
  std::filesystem::remove_all(dir);
}
