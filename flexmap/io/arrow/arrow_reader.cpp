#include "flexmap/io/arrow/arrow_reader.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/io/arrow/arrow_format.h"
#include "flexmap/io/flatbuffer.h"
#include "flexmap/io/lz4_frame.h"

namespace flexmap::io::arrow {

namespace format {

const char* type_id_name(uint8_t id) {
  static const char* const names[] = {"NONE",          "Null",      "Int",           "FloatingPoint",
                                      "Binary",        "Utf8",      "Bool",          "Decimal",
                                      "Date",          "Time",      "Timestamp",     "Interval",
                                      "List",          "Struct",    "Union",         "FixedSizeBinary",
                                      "FixedSizeList", "Map",       "Duration",      "LargeBinary",
                                      "LargeUtf8",     "LargeList", "RunEndEncoded", "BinaryView",
                                      "Utf8View",      "ListView",  "LargeListView"};
  return id < sizeof(names) / sizeof(names[0]) ? names[id] : "unknown";
}

bool is_nested(uint8_t id) {
  switch (id) {
    case kList:
    case kStruct:
    case kUnion:
    case kFixedSizeList:
    case kMap:
    case kLargeList:
    case kRunEndEncoded:
    case kListView:
    case kLargeListView:
      return true;
    default:
      return false;
  }
}

}  // namespace format

namespace {

namespace fmt = format;

[[noreturn]] void fail(const std::string& message) { throw Error(ErrorKind::kInput, message); }

std::string column_context(const Column& c) { return "column '" + c.name() + "' (" + type_name(c.type()) + ")"; }

// The column type of a schema field, or an error naming the column.
ColumnType field_type(const flatbuffer::Table& field, const std::string& name) {
  const std::string where = "column '" + name + "': ";
  if (field.has(fmt::field::kDictionary)) fail(where + "dictionary-encoded columns are not supported");
  const auto id = field.scalar<uint8_t>(fmt::field::kTypeType, fmt::kNone);
  if (fmt::is_nested(id) || field.vector(fmt::field::kChildren).size() > 0) {
    fail(where + "nested type " + fmt::type_id_name(id) + " is not supported (flat columns only)");
  }
  switch (id) {
    case fmt::kBool:
      return ColumnType::kBool;
    case fmt::kUtf8:
      return ColumnType::kUtf8;
    case fmt::kLargeUtf8:
      return ColumnType::kLargeUtf8;
    case fmt::kInt: {
      const flatbuffer::Table t = field.table(fmt::field::kType, "an Int column's type");
      const auto bits = t.scalar<int32_t>(fmt::int_type::kBitWidth, 0);
      const bool is_signed = t.scalar<uint8_t>(fmt::int_type::kIsSigned, 0) != 0;
      switch (bits) {
        case 8:
          return is_signed ? ColumnType::kInt8 : ColumnType::kUInt8;
        case 16:
          return is_signed ? ColumnType::kInt16 : ColumnType::kUInt16;
        case 32:
          return is_signed ? ColumnType::kInt32 : ColumnType::kUInt32;
        case 64:
          return is_signed ? ColumnType::kInt64 : ColumnType::kUInt64;
        default:
          fail(where + "an integer of " + std::to_string(bits) + " bits");
      }
    }
    case fmt::kFloatingPoint: {
      const flatbuffer::Table t = field.table(fmt::field::kType, "a FloatingPoint column's type");
      switch (t.scalar<int16_t>(fmt::float_type::kPrecision, -1)) {
        case fmt::kHalf:
          return ColumnType::kFloat16;
        case fmt::kSingle:
          return ColumnType::kFloat32;
        case fmt::kDouble:
          return ColumnType::kFloat64;
        default:
          fail(where + "an unknown floating-point precision");
      }
    }
    default:
      fail(where + "type " + fmt::type_id_name(id) +
           " is not supported (bool, int8..int64, uint8..uint64, float16/32/64, utf8 and large_utf8 are)");
  }
}

int buffer_count(ColumnType type) { return is_string(type) ? 3 : 2; }

// One record batch's buffers, decoded.
class BatchBody {
 public:
  BatchBody(const uint8_t* body, size_t size, bool lz4, size_t& decoded_budget, Table& table)
      : body_(body), size_(size), lz4_(lz4), budget_(decoded_budget), table_(table) {}

  // Buffer {offset, length} of the body, decompressed when the batch is compressed.
  std::pair<const uint8_t*, size_t> get(int64_t offset, int64_t length) {
    if (offset < 0 || length < 0 || static_cast<uint64_t>(offset) > size_ ||
        static_cast<uint64_t>(length) > size_ - static_cast<size_t>(offset)) {
      fail("buffer [" + std::to_string(offset) + ", +" + std::to_string(length) + ") lies outside the " +
           std::to_string(size_) + "-byte message body");
    }
    const uint8_t* p = body_ + offset;
    const auto n = static_cast<size_t>(length);
    if (!lz4_ || n == 0) return {p, n};
    if (n < 8) fail("a compressed buffer of " + std::to_string(n) + " bytes has no length prefix");
    int64_t raw_length;
    std::memcpy(&raw_length, p, 8);
    if (raw_length == -1) {  // stored uncompressed
      ++table_.raw_buffers;
      return {p + 8, n - 8};
    }
    if (raw_length < 0 || static_cast<uint64_t>(raw_length) > lz4_max_expansion(n - 8)) {
      fail("a compressed buffer states an uncompressed length of " + std::to_string(raw_length) + " for " +
           std::to_string(n - 8) + " compressed bytes (beyond LZ4's ratio: refused)");
    }
    charge(static_cast<size_t>(raw_length));
    ++table_.lz4_buffers;
    owned_.emplace_back(static_cast<size_t>(raw_length));
    lz4_frame_decompress(p + 8, n - 8, owned_.back().data(), owned_.back().size());
    return {owned_.back().data(), owned_.back().size()};
  }

  // Counts `bytes` against the file's decode limit (kMaxArrowDecodedBytes).
  void charge(size_t bytes) {
    if (bytes > budget_) {
      fail("decoding needs more than the limit of " + std::to_string(kMaxArrowDecodedBytes) +
           " bytes (a corrupt length, or batches repeated)");
    }
    budget_ -= bytes;
  }

 private:
  const uint8_t* body_;
  size_t size_;
  bool lz4_;
  size_t& budget_;
  Table& table_;
  std::vector<std::vector<uint8_t>> owned_;
};

// `len` elements of `width` bytes fit `n` bytes.
bool fits(int64_t len, size_t width, size_t n) { return static_cast<uint64_t>(len) <= n / width; }

void append_validity(Column& c, std::pair<const uint8_t*, size_t> bitmap, int64_t len, int64_t null_count) {
  auto& valid = c.validity();
  if (null_count == 0) {
    valid.insert(valid.end(), static_cast<size_t>(len), 1);
    return;
  }
  if (!fits(len, 1, bitmap.second * 8)) {
    fail("the null bitmap has " + std::to_string(bitmap.second) + " bytes for " + std::to_string(len) + " rows");
  }
  int64_t nulls = 0;
  for (int64_t i = 0; i < len; ++i) {
    const uint8_t bit = (bitmap.first[i / 8] >> (i % 8)) & 1u;
    valid.push_back(bit);
    nulls += bit == 0;
  }
  if (nulls != null_count) {
    fail("the null count says " + std::to_string(null_count) + ", the bitmap has " + std::to_string(nulls));
  }
}

template <class Offset>
void append_strings(Column& c, std::pair<const uint8_t*, size_t> offsets, std::pair<const uint8_t*, size_t> chars,
                    int64_t len) {
  if (len == 0) return;
  if (!fits(len + 1, sizeof(Offset), offsets.second)) {
    fail("the offsets buffer has " + std::to_string(offsets.second) + " bytes for " + std::to_string(len) + " rows");
  }
  auto at = [&](int64_t i) {
    Offset v;
    std::memcpy(&v, offsets.first + static_cast<size_t>(i) * sizeof(Offset), sizeof(Offset));
    return static_cast<int64_t>(v);
  };
  const int64_t first = at(0), last = at(len);
  if (first < 0 || last < first || static_cast<uint64_t>(last) > chars.second) {
    fail("string offsets [" + std::to_string(first) + ", " + std::to_string(last) + "] do not fit the " +
         std::to_string(chars.second) + "-byte data buffer");
  }
  const int64_t base = static_cast<int64_t>(c.chars().size());
  int64_t previous = first;
  for (int64_t i = 1; i <= len; ++i) {
    const int64_t v = at(i);
    if (v < previous || v > last) fail("string offsets decrease at row " + std::to_string(i - 1));
    previous = v;
    c.offsets().push_back(base + v - first);
  }
  c.chars().append(reinterpret_cast<const char*>(chars.first) + first, static_cast<size_t>(last - first));
}

// Appends one batch's values of column c (buffers [b, b + buffer_count)).
void append_values(Column& c, BatchBody& body, const flatbuffer::Vector& buffers, size_t b, int64_t len,
                   int64_t null_count) {
  auto buffer = [&](size_t i) {
    return body.get(buffers.struct_field<int64_t>(b + i, fmt::kBufferSize, 0),
                    buffers.struct_field<int64_t>(b + i, fmt::kBufferSize, 8));
  };
  // The row count is bounded by the values (or offsets) buffer before anything is appended, and
  // what the batch adds to the column is charged to the decode limit.
  const auto values = buffer(1);
  std::pair<const uint8_t*, size_t> chars{nullptr, 0};
  size_t added = 0;
  if (c.type() == ColumnType::kBool) {
    if (!fits(len, 1, values.second * 8)) fail("the values buffer is too short for " + std::to_string(len) + " rows");
    added = 2 * static_cast<size_t>(len);
  } else if (is_string(c.type())) {
    const size_t ow = c.type() == ColumnType::kUtf8 ? 4 : 8;
    if (len > 0 && static_cast<uint64_t>(len) >= values.second / ow) {
      fail("the offsets buffer has " + std::to_string(values.second) + " bytes for " + std::to_string(len) + " rows");
    }
    chars = buffer(2);
    added = 9 * static_cast<size_t>(len) + chars.second;
  } else {
    const auto w = static_cast<size_t>(byte_width(c.type()));
    if (!fits(len, w, values.second)) {
      fail("the values buffer has " + std::to_string(values.second) + " bytes for " + std::to_string(len) + " rows");
    }
    added = (w + 1) * static_cast<size_t>(len);
  }
  body.charge(added);
  append_validity(c, buffer(0), len, null_count);
  if (c.type() == ColumnType::kBool) {
    for (int64_t i = 0; i < len; ++i) c.values().push_back((values.first[i / 8] >> (i % 8)) & 1u);
  } else if (c.type() == ColumnType::kUtf8) {
    append_strings<int32_t>(c, values, chars, len);
  } else if (c.type() == ColumnType::kLargeUtf8) {
    append_strings<int64_t>(c, values, chars, len);
  } else {
    const auto w = static_cast<size_t>(byte_width(c.type()));
    c.values().insert(c.values().end(), values.first, values.first + static_cast<size_t>(len) * w);
  }
}

struct Block {
  int64_t offset = 0;
  int32_t meta_length = 0;
  int64_t body_length = 0;
};

// Reads record batch `block` into the columns.
void read_batch(const flatbuffer::Bytes file, size_t data_end, const Block& block, std::vector<Column>& columns,
                Table& table, size_t& budget) {
  if (block.offset < 8 || block.meta_length < 8 || block.body_length < 0 ||
      static_cast<uint64_t>(block.offset) > data_end ||
      static_cast<uint64_t>(block.meta_length) > data_end - static_cast<size_t>(block.offset) ||
      static_cast<uint64_t>(block.body_length) >
          data_end - static_cast<size_t>(block.offset) - static_cast<size_t>(block.meta_length)) {
    fail("the block at " + std::to_string(block.offset) + " (metadata " + std::to_string(block.meta_length) +
         ", body " + std::to_string(block.body_length) + " bytes) lies outside the file");
  }
  const auto at = static_cast<size_t>(block.offset);
  size_t meta_at = at + 4;
  auto meta_length = static_cast<uint32_t>(file.load<int32_t>(at, "message"));
  if (meta_length == fmt::kContinuation) {
    meta_length = static_cast<uint32_t>(file.load<int32_t>(at + 4, "message"));
    meta_at = at + 8;
  }
  if (meta_length == 0 || meta_length > static_cast<size_t>(block.meta_length) - (meta_at - at)) {
    fail("a message's metadata length " + std::to_string(meta_length) + " does not fit its block");
  }
  const flatbuffer::Table message = flatbuffer::Table::root(flatbuffer::Bytes(file.data() + meta_at, meta_length));
  const auto header_type = message.scalar<uint8_t>(fmt::message::kHeaderType, 0);
  if (header_type != fmt::kHeaderRecordBatch) {
    fail(std::string("a record-batch block holds a ") + (header_type == fmt::kHeaderDictionaryBatch
                                                             ? "dictionary batch (dictionaries are not supported)"
                                                             : "message of type " + std::to_string(header_type)));
  }
  const flatbuffer::Table batch = message.table(fmt::message::kHeader, "a record batch's header");
  const auto length = batch.scalar<int64_t>(fmt::record_batch::kLength, 0);
  if (length < 0) fail("a record batch of " + std::to_string(length) + " rows");
  bool lz4 = false;
  if (batch.has(fmt::record_batch::kCompression)) {
    const flatbuffer::Table c = batch.table(fmt::record_batch::kCompression, "the compression");
    const auto codec = c.scalar<int8_t>(fmt::compression::kCodec, fmt::kLz4Frame);
    const std::string first = columns.empty() ? "" : "column '" + columns[0].name() + "': ";
    if (codec == fmt::kZstd) fail(first + "buffers are ZSTD-compressed, which is not supported (LZ4_FRAME is)");
    if (codec != fmt::kLz4Frame) fail(first + "unknown compression codec " + std::to_string(codec));
    if (c.scalar<int8_t>(fmt::compression::kMethod, fmt::kMethodBuffer) != fmt::kMethodBuffer) {
      fail(first + "unknown body compression method");
    }
    lz4 = true;
    table.compression = "lz4_frame";
  }
  if (batch.vector(fmt::record_batch::kVariadicCounts).size() > 0)
    fail("variadic buffers (view types) are not supported");
  const flatbuffer::Vector nodes = batch.vector(fmt::record_batch::kNodes);
  const flatbuffer::Vector buffers = batch.vector(fmt::record_batch::kBuffers);
  size_t expected_buffers = 0;
  for (const auto& c : columns) expected_buffers += static_cast<size_t>(buffer_count(c.type()));
  if (nodes.size() != columns.size() || buffers.size() != expected_buffers) {
    fail("a record batch has " + std::to_string(nodes.size()) + " field nodes and " + std::to_string(buffers.size()) +
         " buffers, the schema needs " + std::to_string(columns.size()) + " and " + std::to_string(expected_buffers));
  }
  BatchBody body(file.data() + at + static_cast<size_t>(block.meta_length), static_cast<size_t>(block.body_length), lz4,
                 budget, table);
  size_t b = 0;
  for (size_t i = 0; i < columns.size(); ++i) {
    Column& c = columns[i];
    try {
      const auto len = nodes.struct_field<int64_t>(i, fmt::kFieldNodeSize, 0);
      const auto nulls = nodes.struct_field<int64_t>(i, fmt::kFieldNodeSize, 8);
      if (len != length) fail("has " + std::to_string(len) + " rows in a batch of " + std::to_string(length));
      if (nulls < 0 || nulls > len)
        fail("a null count of " + std::to_string(nulls) + " for " + std::to_string(len) + " rows");
      append_values(c, body, buffers, b, len, nulls);
    } catch (const Error& e) {
      throw e.with_context(column_context(c));
    }
    b += static_cast<size_t>(buffer_count(c.type()));
  }
}

Table parse(const uint8_t* data, size_t size, const std::string& source) {
  const flatbuffer::Bytes file(data, size);
  if (size >= 4 && std::memcmp(data, "FEA1", 4) == 0) {
    fail("a Feather v1 file, which is not supported (Feather v2 = the Arrow IPC file format is)");
  }
  if (size >= 4 && file.load<uint32_t>(0, "magic") == fmt::kContinuation) {
    fail("an Arrow IPC stream, not an Arrow IPC file (no ARROW1 magic)");
  }
  if (size < 18 || std::memcmp(data, fmt::kMagic, 6) != 0 || std::memcmp(data + size - 6, fmt::kMagic, 6) != 0) {
    fail("not an Arrow IPC file (ARROW1 magic missing at its start or end; " + std::to_string(size) + " bytes)");
  }
  const auto footer_length = file.load<int32_t>(size - 10, "footer length");
  if (footer_length <= 0 || static_cast<size_t>(footer_length) > size - 18) {
    fail("the footer length " + std::to_string(footer_length) + " does not fit the file");
  }
  const size_t footer_at = size - 10 - static_cast<size_t>(footer_length);
  const flatbuffer::Table footer =
      flatbuffer::Table::root(flatbuffer::Bytes(data + footer_at, static_cast<size_t>(footer_length)));
  const auto version = footer.scalar<int16_t>(fmt::footer::kVersion, 0);
  if (version < fmt::kV4) fail("metadata version " + std::to_string(version + 1) + " is not supported (V4 and V5 are)");
  const flatbuffer::Table schema = footer.table(fmt::footer::kSchema, "the footer's schema");
  if (schema.scalar<int16_t>(fmt::schema::kEndianness, 0) != 0) fail("a big-endian file, which is not supported");

  Table table(source);
  std::vector<Column> columns;
  const flatbuffer::Vector fields = schema.vector(fmt::schema::kFields);
  for (size_t i = 0; i < fields.size(); ++i) {
    const flatbuffer::Table f = fields.table(i);
    const std::string name(f.string(fmt::field::kName));
    columns.emplace_back(name, field_type(f, name));
  }
  if (footer.vector(fmt::footer::kDictionaries).size() > 0)
    fail("the file holds dictionaries, which are not supported");
  const flatbuffer::Vector blocks = footer.vector(fmt::footer::kRecordBatches);
  size_t budget = kMaxArrowDecodedBytes;
  int64_t previous_end = 8;  // batches follow each other (so none is read twice)
  for (size_t i = 0; i < blocks.size(); ++i) {
    Block block;
    block.offset = blocks.struct_field<int64_t>(i, fmt::kBlockSize, 0);
    block.meta_length = blocks.struct_field<int32_t>(i, fmt::kBlockSize, 8);
    block.body_length = blocks.struct_field<int64_t>(i, fmt::kBlockSize, 16);
    try {
      if (block.offset < previous_end) fail("the record batches overlap or are out of order");
      read_batch(file, footer_at, block, columns, table, budget);
    } catch (const Error& e) {
      throw e.with_context("record batch " + std::to_string(i));
    }
    previous_end = block.offset + block.meta_length + block.body_length;  // within the file (read_batch checked)
  }
  for (auto& c : columns) table.add(std::move(c));
  table.num_batches = static_cast<int64_t>(blocks.size());
  return table;
}

}  // namespace

Table parse_arrow_file(const uint8_t* data, size_t size, const std::string& source) {
  try {
    return parse(data, size, source);
  } catch (const Error& e) {
    throw e.with_context(source);
  }
}

Table read_arrow_file(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw input_error(path, "cannot read the Arrow file: " + ec.message());
  if (size > kMaxArrowFileBytes) {
    throw input_error(path, "an Arrow file of " + std::to_string(size) + " bytes is beyond the reader's limit of " +
                                std::to_string(kMaxArrowFileBytes));
  }
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  std::ifstream in(path, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()))) {
    throw input_error(path, "cannot read the Arrow file");
  }
  return parse_arrow_file(bytes.data(), bytes.size(), path);
}

}  // namespace flexmap::io::arrow
