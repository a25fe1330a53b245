#pragma once
// One run per work dir (docs/reliability.md): <work_dir>/.lock, held with flock(2) for the life
// of the process. A second run on the same folder stops at once with an error naming the holder
// (its pid, app, host and start time, which the file records). The kernel drops the lock when
// its holder dies, even by SIGKILL, so a lock file left by a dead process is taken over, with a
// log line naming the process it came from. (flock is per host: on a network file system shared
// by several hosts, give each run its own work dir.)
#include <string>

namespace flexmap {

class WorkDirLock {
 public:
  // Takes the lock of `work_dir` (created if missing) for `app`. Throws flexmap::Error (kRuntime)
  // "<work_dir>: in use by process ..." when another process holds it.
  WorkDirLock(const std::string& work_dir, const std::string& app);
  ~WorkDirLock();
  WorkDirLock(const WorkDirLock&) = delete;
  WorkDirLock& operator=(const WorkDirLock&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace flexmap
