#pragma once
// A minimal Arrow IPC file writer, the counterpart of arrow_reader.h: one schema, the table in one
// or more record batches, buffers uncompressed or LZ4_FRAME (a buffer that does not shrink is
// stored raw behind a -1 length, as the format allows), metadata version V5, 8-byte aligned
// buffers, the footer. The synthetic world writes its AV2 copy with it (av2_writer.h).
#include <cstdint>
#include <string>
#include <vector>

#include "flexmap/io/arrow/arrow_table.h"
#include "flexmap/io/flatbuffer.h"

namespace flexmap::io::arrow {

enum class ArrowCompression { kNone, kLz4Frame };

struct ArrowWriteSettings {
  ArrowCompression compression = ArrowCompression::kLz4Frame;
  int64_t rows_per_batch = 0;  // 0: the whole table in one record batch
};

std::string serialize_arrow_file(const Table& table, const ArrowWriteSettings& options = {});
// Writes atomically (a reader never sees half a file). Throws flexmap::Error.
void write_arrow_file(const std::string& path, const Table& table, const ArrowWriteSettings& options = {});

// The pieces, for tests that build files the writer would not (other types, codecs, versions).
namespace arrow_detail {
flatbuffer::TableBuilder field(const Column& column);  // a schema Field
flatbuffer::TableBuilder schema(const std::vector<flatbuffer::TableBuilder>& fields);
struct EncodedBatch {
  flatbuffer::TableBuilder header;  // the RecordBatch table
  std::string body;
};
// Rows [begin, end) of the table as one record batch; `codec` is written into its BodyCompression.
EncodedBatch encode_batch(const Table& table, int64_t begin, int64_t end, const ArrowWriteSettings& options,
                          int8_t codec = 0);
// `block_copies` > 1 lists each batch's block that many times in the footer (a damaged file).
std::string assemble_file(const flatbuffer::TableBuilder& schema, const std::vector<EncodedBatch>& batches,
                          int block_copies = 1);
}  // namespace arrow_detail

}  // namespace flexmap::io::arrow
