#include "flexmap/core/work_dir_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"

namespace flexmap {
namespace {

// The whole content of the open file (the holder's record), at most 4 KB.
std::string read_record(int fd) {
  char buf[4096];
  const ssize_t n = ::pread(fd, buf, sizeof(buf) - 1, 0);
  std::string s(buf, n > 0 ? static_cast<size_t>(n) : 0);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& c : s) {
    if (c == '\n') c = ',';
  }
  return s;
}

}  // namespace

WorkDirLock::WorkDirLock(const std::string& work_dir, const std::string& app) : path_(work_dir + "/.lock") {
  std::error_code ec;
  std::filesystem::create_directories(work_dir, ec);
  if (ec) throw runtime_error(work_dir, "cannot create the work dir: " + ec.message());
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw runtime_error(path_, std::string("cannot open the lock file: ") + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const std::string holder = read_record(fd_);
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) {
      throw runtime_error(work_dir, "in use by another run (" + (holder.empty() ? "process unknown" : holder) +
                                        "); wait for it to end, stop it, or choose another --work-dir");
    }
    throw runtime_error(path_, std::string("cannot lock: ") + std::strerror(err));
  }
  const std::string stale = read_record(fd_);
  if (!stale.empty()) spdlog::info("{}: taking over the lock of a run that is no longer running ({})", path_, stale);
  char host[256] = "?";
  ::gethostname(host, sizeof(host) - 1);
  char when[32] = "?";
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  if (::localtime_r(&now, &tm)) std::strftime(when, sizeof(when), "%Y-%m-%d %H:%M:%S", &tm);
  const std::string record = "pid " + std::to_string(::getpid()) + "\n" + "app " + app + "\n" + "host " + host + "\n" +
                             "started " + when + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, record.data(), record.size(), 0) != static_cast<ssize_t>(record.size())) {
    spdlog::warn("{}: cannot record this process in the lock file: {}", path_, std::strerror(errno));
  }
}

WorkDirLock::~WorkDirLock() {
  if (fd_ < 0) return;
  if (::ftruncate(fd_, 0) != 0) {
    // An empty record is only informative; the lock itself goes with the descriptor.
  }
  ::flock(fd_, LOCK_UN);
  ::close(fd_);
}

}  // namespace flexmap
