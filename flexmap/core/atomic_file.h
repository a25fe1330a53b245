#pragma once
// Atomic file writes: the content goes to "<path>.tmp.<pid>" first, is flushed and fsync'ed, then
// renamed over `path` (and the folder fsync'ed), so a reader never sees a half-written config,
// checkpoint or cache file, even after a crash or a power loss. A write that fails (a full disk)
// throws and leaves `path` as it was.
#include <functional>
#include <ostream>
#include <string>

namespace flexmap {

// Writes `content` to `path` atomically. Parent folders are created. Throws flexmap::Error.
void write_file_atomic(const std::string& path, const std::string& content);

// Streams into a temp file through `writer`, then renames. For large binary outputs.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& writer);

}  // namespace flexmap
