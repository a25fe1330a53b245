#pragma once
// An Arrow table in memory: named, typed columns of equal length, each value valid or null. This
// is what the Arrow IPC file reader returns (arrow_reader.h) and what the writer takes
// (arrow_writer.h). The column types are the flat ones AV2 and the synthetic world use: bool,
// int8..int64, uint8..uint64, float16/32/64, utf8 and large_utf8.
//
// Values are kept as the file has them (little-endian, fixed width; strings as offsets + bytes);
// the accessors convert and every misuse (a null read as a value, a string read as a number, a
// missing column) throws flexmap::Error (kInput) naming the file and the column.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace flexmap::io::arrow {

enum class ColumnType {
  kBool,
  kInt8,
  kInt16,
  kInt32,
  kInt64,
  kUInt8,
  kUInt16,
  kUInt32,
  kUInt64,
  kFloat16,
  kFloat32,
  kFloat64,
  kUtf8,
  kLargeUtf8
};

const char* type_name(ColumnType type);  // "float64", "large_utf8", ...
bool is_integer(ColumnType type);
bool is_floating(ColumnType type);
bool is_string(ColumnType type);
int byte_width(ColumnType type);  // fixed-width types; 0 for bool (bits) and strings

// IEEE 754 half precision <-> float (round to nearest even; infinities and NaN kept).
float half_to_float(uint16_t h);
uint16_t float_to_half(float f);

class Column {
 public:
  Column() = default;
  Column(std::string name, ColumnType type) : name_(std::move(name)), type_(type) {}

  // Builders (the writer's input, tests): every value valid; set_null() marks one null.
  static Column integers(std::string name, ColumnType type, const std::vector<int64_t>& values);
  static Column uint64s(std::string name, const std::vector<uint64_t>& values);
  static Column floats(std::string name, ColumnType type, const std::vector<double>& values);
  static Column strings(std::string name, const std::vector<std::string>& values, bool large = false);
  static Column bools(std::string name, const std::vector<bool>& values);
  Column& set_null(int64_t row);

  const std::string& name() const { return name_; }
  ColumnType type() const { return type_; }
  int64_t size() const { return static_cast<int64_t>(valid_.size()); }
  int64_t null_count() const;
  bool is_null(int64_t row) const { return valid_.at(static_cast<size_t>(row)) == 0; }

  // Value accessors; `source` (the file) names the column in errors. A null value is an error.
  int64_t integer(int64_t row, const std::string& source = "") const;  // integer and bool columns
  uint64_t uint64(int64_t row, const std::string& source = "") const;  // non-negative integers
  double number(int64_t row, const std::string& source = "") const;    // any numeric column
  std::string_view text(int64_t row, const std::string& source = "") const;
  bool flag(int64_t row, const std::string& source = "") const;

  // The raw storage (reader and writer).
  std::vector<uint8_t>& validity() { return valid_; }   // one byte per row: 1 valid, 0 null
  std::vector<uint8_t>& values() { return values_; }    // fixed width: size() * width bytes; bool: one byte per row
  std::vector<int64_t>& offsets() { return offsets_; }  // strings: size() + 1 offsets into chars()
  std::string& chars() { return chars_; }               // strings: the bytes
  const std::vector<uint8_t>& validity() const { return valid_; }
  const std::vector<uint8_t>& values() const { return values_; }
  const std::vector<int64_t>& offsets() const { return offsets_; }
  const std::string& chars() const { return chars_; }

 private:
  [[noreturn]] void fail(const std::string& source, int64_t row, const std::string& message) const;
  void check(int64_t row, const std::string& source) const;  // in range and not null
  template <class T> T raw(int64_t row) const;

  std::string name_;
  ColumnType type_ = ColumnType::kInt64;
  std::vector<uint8_t> valid_;
  std::vector<uint8_t> values_;
  std::vector<int64_t> offsets_{0};
  std::string chars_;
};

class Table {
 public:
  Table() = default;
  explicit Table(std::string source) : source_(std::move(source)) {}

  // Adds a column; its length must match the others' (throws otherwise).
  Table& add(Column column);

  const std::string& source() const { return source_; }  // the file (errors name it)
  int64_t num_rows() const { return num_rows_; }
  const std::vector<Column>& columns() const { return columns_; }
  bool has(const std::string& name) const;
  // The column `name`; throws naming the file, the column and the columns there are.
  const Column& column(const std::string& name) const;
  // A whole column, every value required (a null is an error naming the row).
  std::vector<double> numbers(const std::string& name) const;
  std::vector<int64_t> integers(const std::string& name) const;
  std::vector<std::string> strings(const std::string& name) const;

  // How the file stored its buffers ("uncompressed", "lz4_frame"); set by the reader.
  std::string compression = "uncompressed";
  int64_t num_batches = 0;  // record batches in the file (reader)
  // Non-empty buffers of a compressed file: LZ4 frames, and those stored raw (-1 length).
  int64_t lz4_buffers = 0, raw_buffers = 0;

 private:
  std::string source_;
  int64_t num_rows_ = 0;
  std::vector<Column> columns_;
};

}  // namespace flexmap::io::arrow
