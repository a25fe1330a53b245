#include "flexmap/io/arrow/arrow_table.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "flexmap/core/error.h"

namespace flexmap::io::arrow {

const char* type_name(ColumnType type) {
  switch (type) {
    case ColumnType::kBool:
      return "bool";
    case ColumnType::kInt8:
      return "int8";
    case ColumnType::kInt16:
      return "int16";
    case ColumnType::kInt32:
      return "int32";
    case ColumnType::kInt64:
      return "int64";
    case ColumnType::kUInt8:
      return "uint8";
    case ColumnType::kUInt16:
      return "uint16";
    case ColumnType::kUInt32:
      return "uint32";
    case ColumnType::kUInt64:
      return "uint64";
    case ColumnType::kFloat16:
      return "float16";
    case ColumnType::kFloat32:
      return "float32";
    case ColumnType::kFloat64:
      return "float64";
    case ColumnType::kUtf8:
      return "utf8";
    case ColumnType::kLargeUtf8:
      return "large_utf8";
  }
  return "?";
}

bool is_integer(ColumnType type) { return type >= ColumnType::kInt8 && type <= ColumnType::kUInt64; }
bool is_floating(ColumnType type) { return type >= ColumnType::kFloat16 && type <= ColumnType::kFloat64; }
bool is_string(ColumnType type) { return type == ColumnType::kUtf8 || type == ColumnType::kLargeUtf8; }

int byte_width(ColumnType type) {
  switch (type) {
    case ColumnType::kInt8:
    case ColumnType::kUInt8:
      return 1;
    case ColumnType::kInt16:
    case ColumnType::kUInt16:
    case ColumnType::kFloat16:
      return 2;
    case ColumnType::kInt32:
    case ColumnType::kUInt32:
    case ColumnType::kFloat32:
      return 4;
    case ColumnType::kInt64:
    case ColumnType::kUInt64:
    case ColumnType::kFloat64:
      return 8;
    default:
      return 0;
  }
}

float half_to_float(uint16_t h) {
  const uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
  const uint32_t exp = (h >> 10) & 0x1fu, mant = h & 0x3ffu;
  if (exp == 0) {
    const float f = std::ldexp(static_cast<float>(mant), -24);  // zero or subnormal
    return sign ? -f : f;
  }
  const uint32_t bits = sign | (exp == 31 ? 0x7f800000u | (mant << 13) : ((exp + 112) << 23) | (mant << 13));
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

uint16_t float_to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint32_t sign = (x >> 16) & 0x8000u;
  const int32_t exp = static_cast<int32_t>((x >> 23) & 0xffu) - 127 + 15;
  uint32_t mant = x & 0x7fffffu;
  if ((x & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>(sign | 0x7e00u);  // NaN
  if (exp >= 31) return static_cast<uint16_t>(sign | 0x7c00u);                        // overflow, infinity
  if (exp <= 0) {                                                                     // subnormal or zero
    if (exp < -10) return static_cast<uint16_t>(sign);
    mant |= 0x800000u;
    const int shift = 14 - exp;
    uint32_t half = mant >> shift;
    const uint32_t rem = mant & ((1u << shift) - 1), halfway = 1u << (shift - 1);
    if (rem > halfway || (rem == halfway && (half & 1u))) ++half;
    return static_cast<uint16_t>(sign | half);
  }
  uint32_t half = (static_cast<uint32_t>(exp) << 10) | (mant >> 13);
  const uint32_t rem = mant & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (half & 1u))) ++half;  // a carry into the exponent is right
  return static_cast<uint16_t>(sign | half);
}

// ---------------------------------------------------------------------------------------------

namespace {

template <class T> void append_value(std::vector<uint8_t>& bytes, T v) {
  const size_t at = bytes.size();
  bytes.resize(at + sizeof(T));
  std::memcpy(bytes.data() + at, &v, sizeof(T));
}

}  // namespace

Column Column::integers(std::string name, ColumnType type, const std::vector<int64_t>& values) {
  if (!is_integer(type))
    throw runtime_error("Column::integers", std::string("not an integer type: ") + type_name(type));
  Column c(std::move(name), type);
  for (int64_t v : values) {
    switch (type) {
      case ColumnType::kInt8:
        append_value(c.values_, static_cast<int8_t>(v));
        break;
      case ColumnType::kInt16:
        append_value(c.values_, static_cast<int16_t>(v));
        break;
      case ColumnType::kInt32:
        append_value(c.values_, static_cast<int32_t>(v));
        break;
      case ColumnType::kUInt8:
        append_value(c.values_, static_cast<uint8_t>(v));
        break;
      case ColumnType::kUInt16:
        append_value(c.values_, static_cast<uint16_t>(v));
        break;
      case ColumnType::kUInt32:
        append_value(c.values_, static_cast<uint32_t>(v));
        break;
      default:
        append_value(c.values_, v);
        break;  // int64, uint64 (two's complement bits)
    }
  }
  c.valid_.assign(values.size(), 1);
  return c;
}

Column Column::uint64s(std::string name, const std::vector<uint64_t>& values) {
  Column c(std::move(name), ColumnType::kUInt64);
  for (uint64_t v : values) append_value(c.values_, v);
  c.valid_.assign(values.size(), 1);
  return c;
}

Column Column::floats(std::string name, ColumnType type, const std::vector<double>& values) {
  if (!is_floating(type)) throw runtime_error("Column::floats", std::string("not a float type: ") + type_name(type));
  Column c(std::move(name), type);
  for (double v : values) {
    if (type == ColumnType::kFloat16) {
      append_value(c.values_, float_to_half(static_cast<float>(v)));
    } else if (type == ColumnType::kFloat32) {
      append_value(c.values_, static_cast<float>(v));
    } else {
      append_value(c.values_, v);
    }
  }
  c.valid_.assign(values.size(), 1);
  return c;
}

Column Column::strings(std::string name, const std::vector<std::string>& values, bool large) {
  Column c(std::move(name), large ? ColumnType::kLargeUtf8 : ColumnType::kUtf8);
  for (const auto& v : values) {
    c.chars_ += v;
    c.offsets_.push_back(static_cast<int64_t>(c.chars_.size()));
  }
  c.valid_.assign(values.size(), 1);
  return c;
}

Column Column::bools(std::string name, const std::vector<bool>& values) {
  Column c(std::move(name), ColumnType::kBool);
  for (bool v : values) c.values_.push_back(v ? 1 : 0);
  c.valid_.assign(values.size(), 1);
  return c;
}

Column& Column::set_null(int64_t row) {
  valid_.at(static_cast<size_t>(row)) = 0;
  return *this;
}

int64_t Column::null_count() const {
  int64_t n = 0;
  for (uint8_t v : valid_) n += v == 0;
  return n;
}

void Column::fail(const std::string& source, int64_t row, const std::string& message) const {
  std::string where = source.empty() ? "" : source + ": ";
  where += "column '" + name_ + "' (" + type_name(type_) + ")";
  if (row >= 0) where += ", row " + std::to_string(row);
  throw input_error(where, message);
}

void Column::check(int64_t row, const std::string& source) const {
  if (row < 0 || row >= size()) fail(source, row, "row out of range (" + std::to_string(size()) + " rows)");
  if (!valid_[static_cast<size_t>(row)]) fail(source, row, "the value is null");
}

template <class T> T Column::raw(int64_t row) const {
  T v;
  std::memcpy(&v, values_.data() + static_cast<size_t>(row) * sizeof(T), sizeof(T));
  return v;
}

int64_t Column::integer(int64_t row, const std::string& source) const {
  check(row, source);
  switch (type_) {
    case ColumnType::kBool:
      return values_[static_cast<size_t>(row)];
    case ColumnType::kInt8:
      return raw<int8_t>(row);
    case ColumnType::kInt16:
      return raw<int16_t>(row);
    case ColumnType::kInt32:
      return raw<int32_t>(row);
    case ColumnType::kInt64:
      return raw<int64_t>(row);
    case ColumnType::kUInt8:
      return raw<uint8_t>(row);
    case ColumnType::kUInt16:
      return raw<uint16_t>(row);
    case ColumnType::kUInt32:
      return raw<uint32_t>(row);
    case ColumnType::kUInt64: {
      const uint64_t v = raw<uint64_t>(row);
      if (v > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
        fail(source, row, std::to_string(v) + " does not fit int64");
      }
      return static_cast<int64_t>(v);
    }
    default:
      fail(source, row, "an integer column is expected");
  }
}

uint64_t Column::uint64(int64_t row, const std::string& source) const {
  check(row, source);
  if (type_ == ColumnType::kUInt64) return raw<uint64_t>(row);
  const int64_t v = integer(row, source);
  if (v < 0) fail(source, row, std::to_string(v) + " is negative");
  return static_cast<uint64_t>(v);
}

double Column::number(int64_t row, const std::string& source) const {
  check(row, source);
  switch (type_) {
    case ColumnType::kFloat16:
      return half_to_float(raw<uint16_t>(row));
    case ColumnType::kFloat32:
      return raw<float>(row);
    case ColumnType::kFloat64:
      return raw<double>(row);
    case ColumnType::kUInt64:
      return static_cast<double>(raw<uint64_t>(row));
    default:
      if (is_integer(type_)) return static_cast<double>(integer(row, source));
      fail(source, row, "a numeric column is expected");
  }
}

std::string_view Column::text(int64_t row, const std::string& source) const {
  check(row, source);
  if (!is_string(type_)) fail(source, row, "a string column is expected");
  const auto r = static_cast<size_t>(row);
  return std::string_view(chars_).substr(static_cast<size_t>(offsets_[r]),
                                         static_cast<size_t>(offsets_[r + 1] - offsets_[r]));
}

bool Column::flag(int64_t row, const std::string& source) const {
  check(row, source);
  if (type_ != ColumnType::kBool) fail(source, row, "a bool column is expected");
  return values_[static_cast<size_t>(row)] != 0;
}

// ---------------------------------------------------------------------------------------------

Table& Table::add(Column column) {
  if (!columns_.empty() && column.size() != num_rows_) {
    throw runtime_error(source_, "column '" + column.name() + "' has " + std::to_string(column.size()) +
                                     " rows, the table " + std::to_string(num_rows_));
  }
  num_rows_ = column.size();
  columns_.push_back(std::move(column));
  return *this;
}

bool Table::has(const std::string& name) const {
  for (const auto& c : columns_) {
    if (c.name() == name) return true;
  }
  return false;
}

const Column& Table::column(const std::string& name) const {
  for (const auto& c : columns_) {
    if (c.name() == name) return c;
  }
  std::string names;
  for (const auto& c : columns_) names += (names.empty() ? "" : ", ") + c.name();
  throw input_error(source_, "no column '" + name + "' (the file has: " + names + ")");
}

std::vector<double> Table::numbers(const std::string& name) const {
  const Column& c = column(name);
  std::vector<double> out(static_cast<size_t>(c.size()));
  for (int64_t i = 0; i < c.size(); ++i) out[static_cast<size_t>(i)] = c.number(i, source_);
  return out;
}

std::vector<int64_t> Table::integers(const std::string& name) const {
  const Column& c = column(name);
  std::vector<int64_t> out(static_cast<size_t>(c.size()));
  for (int64_t i = 0; i < c.size(); ++i) out[static_cast<size_t>(i)] = c.integer(i, source_);
  return out;
}

std::vector<std::string> Table::strings(const std::string& name) const {
  const Column& c = column(name);
  std::vector<std::string> out(static_cast<size_t>(c.size()));
  for (int64_t i = 0; i < c.size(); ++i) out[static_cast<size_t>(i)] = std::string(c.text(i, source_));
  return out;
}

}  // namespace flexmap::io::arrow
