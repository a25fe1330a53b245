#pragma once
// The Arrow IPC file format ("Feather v2", what AV2 ships its tables in), read by the project's own
// code from the format's specification (docs/datasets.md, Argoverse 2):
//   "ARROW1\0\0" | schema message | record-batch messages | footer (flatbuffer) | int32 footer length | "ARROW1"
// The footer gives the schema and the position of every record batch; a message is
// [0xFFFFFFFF] int32 metadata length, a flatbuffer Message, then its body (the buffers).
//
// Supported: any number of record batches; columns bool, int8..int64, uint8..uint64, float16,
// float32, float64, utf8 and large_utf8; null bitmaps; buffers uncompressed or LZ4_FRAME (each an
// int64 uncompressed length, -1 for a buffer stored raw, then one LZ4 frame). Refused with an
// error naming the file and the column: ZSTD, dictionary-encoded and nested columns, any other
// type, big-endian files, Feather v1 and the IPC stream format.
//
// Every offset, length and count is checked against the file before use, so a damaged file ends
// in flexmap::Error (kInput) naming it, never in a crash, a hang or an absurd allocation. Limits:
// files up to kMaxArrowFileBytes, decoded buffers up to kMaxArrowDecodedBytes in all, a stated
// LZ4 length at most lz4_max_expansion() of its compressed size.
#include <cstddef>
#include <cstdint>
#include <string>

#include "flexmap/io/arrow/arrow_table.h"

namespace flexmap::io::arrow {

constexpr size_t kMaxArrowFileBytes = size_t{2} << 30;     // 2 GiB (AV2's largest tables are a few MB)
constexpr size_t kMaxArrowDecodedBytes = size_t{4} << 30;  // 4 GiB of decoded buffers per file

// Reads the Arrow IPC file at `path`; errors name it.
Table read_arrow_file(const std::string& path);
// The same from bytes in memory; errors name `source`.
Table parse_arrow_file(const uint8_t* data, size_t size, const std::string& source);

}  // namespace flexmap::io::arrow
