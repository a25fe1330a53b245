#pragma once
// The pieces of a result file (docs/design.md 4.1, docs/evaluation.md) parsed from io::json::Cursor:
// the meta object and one frame, with every check and message of the reader. Internal to
// result_file_read.cpp (and its tests); the file-level walk is there.
#include <string>

#include "flexmap/evaluation/result_file.h"
#include "flexmap/io/json/json_cursor.h"

namespace flexmap::evaluation::detail {

// The meta object at the cursor. `where` is "<source>: meta".
ResultMeta parse_meta(io::json::Cursor& c, const std::string& where);

// One element of the "frames" list at the cursor. `index` is its position in the list. Sets
// *identity to "<sample>/<view>" as soon as the frame's identity is checked (before its elements),
// so that a caller can report a duplicate frame first, as the checks' order says.
ResultFrame parse_frame(io::json::Cursor& c, const ResultMeta& meta, FileKind kind, const std::string& source,
                        size_t index, std::string* identity);

}  // namespace flexmap::evaluation::detail
