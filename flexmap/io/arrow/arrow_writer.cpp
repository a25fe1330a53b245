#include "flexmap/io/arrow/arrow_writer.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"
#include "flexmap/io/arrow/arrow_format.h"
#include "flexmap/io/lz4_frame.h"

namespace flexmap::io::arrow {
namespace arrow_detail {
namespace {

namespace fmt = format;

template <class T> void put(std::string& out, T v) {
  const size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(&out[at], &v, sizeof(T));
}

void pad8(std::string& out) { out.resize((out.size() + 7) / 8 * 8, '\0'); }

std::string bitmap(const std::vector<uint8_t>& bytes, int64_t begin, int64_t end) {
  std::string bits(static_cast<size_t>((end - begin + 7) / 8), '\0');
  for (int64_t i = begin; i < end; ++i) {
    if (bytes[static_cast<size_t>(i)])
      bits[static_cast<size_t>((i - begin) / 8)] |= static_cast<char>(1 << ((i - begin) % 8));
  }
  return bits;
}

// The flatbuffer type table and type id of a column.
std::pair<uint8_t, flatbuffer::TableBuilder> type_of(ColumnType type) {
  flatbuffer::TableBuilder t;
  if (is_integer(type)) {
    const bool is_signed = type <= ColumnType::kInt64;
    t.add<int32_t>(fmt::int_type::kBitWidth, 8 * byte_width(type)).add<uint8_t>(fmt::int_type::kIsSigned, is_signed);
    return {fmt::kInt, t};
  }
  if (is_floating(type)) {
    const int16_t precision = type == ColumnType::kFloat16   ? fmt::kHalf
                              : type == ColumnType::kFloat32 ? fmt::kSingle
                                                             : fmt::kDouble;
    t.add<int16_t>(fmt::float_type::kPrecision, precision);
    return {fmt::kFloatingPoint, t};
  }
  if (type == ColumnType::kBool) return {fmt::kBool, t};
  return {type == ColumnType::kUtf8 ? fmt::kUtf8 : fmt::kLargeUtf8, t};
}

}  // namespace

flatbuffer::TableBuilder field(const Column& column) {
  auto [id, type] = type_of(column.type());
  flatbuffer::TableBuilder f;
  f.add_string(fmt::field::kName, column.name())
      .add<uint8_t>(fmt::field::kNullable, 1)
      .add<uint8_t>(fmt::field::kTypeType, id)
      .add_table(fmt::field::kType, std::move(type))
      .add_tables(fmt::field::kChildren, {});
  return f;
}

flatbuffer::TableBuilder schema(const std::vector<flatbuffer::TableBuilder>& fields) {
  flatbuffer::TableBuilder s;
  s.add<int16_t>(fmt::schema::kEndianness, 0).add_tables(fmt::schema::kFields, fields);
  return s;
}

EncodedBatch encode_batch(const Table& table, int64_t begin, int64_t end, const ArrowWriteSettings& options,
                          int8_t codec) {
  const bool lz4 = options.compression == ArrowCompression::kLz4Frame;
  EncodedBatch batch;
  std::string nodes, buffers;
  auto add_buffer = [&](const std::string& raw) {
    pad8(batch.body);
    const size_t at = batch.body.size();
    if (lz4 && !raw.empty()) {
      const std::string frame = lz4_frame_compress(reinterpret_cast<const uint8_t*>(raw.data()), raw.size());
      if (frame.size() < raw.size()) {
        put<int64_t>(batch.body, static_cast<int64_t>(raw.size()));
        batch.body += frame;
      } else {
        put<int64_t>(batch.body, -1);
        batch.body += raw;
      }
    } else {
      batch.body += raw;
    }
    put<int64_t>(buffers, static_cast<int64_t>(at));
    put<int64_t>(buffers, static_cast<int64_t>(batch.body.size() - at));
  };
  const int64_t n = end - begin;
  for (const Column& c : table.columns()) {
    int64_t nulls = 0;
    for (int64_t i = begin; i < end; ++i) nulls += c.validity()[static_cast<size_t>(i)] == 0;
    put<int64_t>(nodes, n);
    put<int64_t>(nodes, nulls);
    add_buffer(nulls > 0 ? bitmap(c.validity(), begin, end) : std::string());
    if (c.type() == ColumnType::kBool) {
      add_buffer(bitmap(c.values(), begin, end));
    } else if (is_string(c.type())) {
      const int64_t first = c.offsets()[static_cast<size_t>(begin)];
      std::string offsets;
      for (int64_t i = begin; i <= end; ++i) {
        const int64_t v = c.offsets()[static_cast<size_t>(i)] - first;
        if (c.type() == ColumnType::kUtf8) {
          if (v > std::numeric_limits<int32_t>::max()) {
            throw runtime_error("column '" + c.name() + "'", "more than 2 GiB of utf8 in one batch (use large_utf8)");
          }
          put<int32_t>(offsets, static_cast<int32_t>(v));
        } else {
          put<int64_t>(offsets, v);
        }
      }
      add_buffer(offsets);
      add_buffer(c.chars().substr(static_cast<size_t>(first),
                                  static_cast<size_t>(c.offsets()[static_cast<size_t>(end)] - first)));
    } else {
      const auto w = static_cast<size_t>(byte_width(c.type()));
      add_buffer(std::string(reinterpret_cast<const char*>(c.values().data()) + static_cast<size_t>(begin) * w,
                             static_cast<size_t>(n) * w));
    }
  }
  pad8(batch.body);
  batch.header.add<int64_t>(fmt::record_batch::kLength, n)
      .add_structs(fmt::record_batch::kNodes, nodes, nodes.size() / fmt::kFieldNodeSize, 8)
      .add_structs(fmt::record_batch::kBuffers, buffers, buffers.size() / fmt::kBufferSize, 8);
  if (lz4) {
    flatbuffer::TableBuilder compression;
    compression.add<int8_t>(fmt::compression::kCodec, codec).add<int8_t>(fmt::compression::kMethod, fmt::kMethodBuffer);
    batch.header.add_table(fmt::record_batch::kCompression, std::move(compression));
  }
  return batch;
}

namespace {

// An encapsulated message: continuation, metadata length, the Message flatbuffer (8-byte padded).
std::string message(uint8_t header_type, const flatbuffer::TableBuilder& header, int64_t body_length) {
  flatbuffer::TableBuilder m;
  m.add<int16_t>(fmt::message::kVersion, fmt::kV5)
      .add<uint8_t>(fmt::message::kHeaderType, header_type)
      .add_table(fmt::message::kHeader, header)
      .add<int64_t>(fmt::message::kBodyLength, body_length);
  const std::string meta = m.finish();
  std::string out;
  put<uint32_t>(out, fmt::kContinuation);
  put<int32_t>(out, static_cast<int32_t>(meta.size()));
  return out + meta;
}

}  // namespace

std::string assemble_file(const flatbuffer::TableBuilder& schema, const std::vector<EncodedBatch>& batches,
                          int block_copies) {
  std::string out(fmt::kMagic, 6);
  out.resize(8, '\0');
  out += message(fmt::kHeaderSchema, schema, 0);
  std::string blocks;
  for (const auto& b : batches) {
    const std::string meta = message(fmt::kHeaderRecordBatch, b.header, static_cast<int64_t>(b.body.size()));
    for (int k = 0; k < block_copies; ++k) {
      put<int64_t>(blocks, static_cast<int64_t>(out.size()));
      put<int32_t>(blocks, static_cast<int32_t>(meta.size()));
      put<int32_t>(blocks, 0);
      put<int64_t>(blocks, static_cast<int64_t>(b.body.size()));
    }
    out += meta;
    out += b.body;
  }
  put<uint32_t>(out, fmt::kContinuation);  // end of stream
  put<int32_t>(out, 0);
  flatbuffer::TableBuilder footer;
  footer.add<int16_t>(fmt::footer::kVersion, fmt::kV5)
      .add_table(fmt::footer::kSchema, schema)
      .add_structs(fmt::footer::kDictionaries, {}, 0, 8)
      .add_structs(fmt::footer::kRecordBatches, blocks, blocks.size() / fmt::kBlockSize, 8);
  const std::string f = footer.finish();
  out += f;
  put<int32_t>(out, static_cast<int32_t>(f.size()));
  out.append(fmt::kMagic, 6);
  return out;
}

}  // namespace arrow_detail

std::string serialize_arrow_file(const Table& table, const ArrowWriteSettings& options) {
  std::vector<flatbuffer::TableBuilder> fields;
  for (const Column& c : table.columns()) fields.push_back(arrow_detail::field(c));
  std::vector<arrow_detail::EncodedBatch> batches;
  const int64_t step = options.rows_per_batch > 0 ? options.rows_per_batch : std::max<int64_t>(table.num_rows(), 1);
  for (int64_t begin = 0; begin < table.num_rows() || (begin == 0 && batches.empty()); begin += step) {
    batches.push_back(arrow_detail::encode_batch(table, begin, std::min(table.num_rows(), begin + step), options));
  }
  return arrow_detail::assemble_file(arrow_detail::schema(fields), batches);
}

void write_arrow_file(const std::string& path, const Table& table, const ArrowWriteSettings& options) {
  write_file_atomic(path, serialize_arrow_file(table, options));
}

}  // namespace flexmap::io::arrow
