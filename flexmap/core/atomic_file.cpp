#include "flexmap/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "flexmap/core/error.h"

namespace fs = std::filesystem;

namespace flexmap {
namespace {

// fsync of a file or a folder; false when it fails.
bool sync_path(const std::string& path, bool folder) {
  const int fd = ::open(path.c_str(), folder ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

}  // namespace

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& writer) {
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw runtime_error(target.parent_path().string(), "cannot create folder: " + ec.message());
  }
  const std::string temp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw runtime_error(temp, "cannot open for writing");
    try {
      writer(out);
    } catch (...) {
      out.close();
      std::remove(temp.c_str());
      throw;
    }
    out.flush();
    if (!out) {
      out.close();
      std::remove(temp.c_str());
      throw runtime_error(temp, "write failed (disk full?)");
    }
  }
  // Durable before it is visible: the data reaches the disk, then the rename, then the folder entry.
  if (!sync_path(temp, false)) {
    std::remove(temp.c_str());
    throw runtime_error(temp, "cannot flush to disk (disk full or I/O error)");
  }
  fs::rename(temp, target, ec);
  if (ec) {
    std::remove(temp.c_str());
    throw runtime_error(path, "cannot rename temp file into place: " + ec.message());
  }
  sync_path(target.has_parent_path() ? target.parent_path().string() : ".", true);
}

void write_file_atomic(const std::string& path, const std::string& content) {
  write_file_atomic(
      path, [&](std::ostream& out) { out.write(content.data(), static_cast<std::streamsize>(content.size())); });
}

}  // namespace flexmap
