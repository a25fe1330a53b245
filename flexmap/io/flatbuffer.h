#pragma once
// A minimal FlatBuffers reader and writer, enough for the Arrow IPC metadata (Schema, Message,
// RecordBatch, Footer; flexmap/io/arrow/arrow_reader.h). Facts from the FlatBuffers binary format:
//   - a buffer starts with a uoffset_t (uint32) to the root table;
//   - a table starts with a soffset_t (int32): its vtable is at table - soffset; the vtable holds
//     uint16 {vtable size, table inline size, one field offset per field id (0 = absent)};
//   - an offset field holds a uoffset_t relative to its own position (always forward);
//   - a vector (and a string) is a uint32 element count followed by the elements (a string also by a NUL).
//
// Reading: every access is bounds-checked against the buffer and throws flexmap::Error (kInput)
// saying what was out of bounds; callers put the file name in front (Error::with_context).
// Writing: TableBuilder describes one table (scalars, child tables, strings, vectors); finish()
// lays the tree out front to back, each child after its parent, every value aligned to its size.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "flexmap/core/error.h"

namespace flexmap::io::flatbuffer {

// A read-only byte range with checked little-endian loads.
class Bytes {
 public:
  Bytes() = default;
  Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  size_t size() const { return size_; }
  const uint8_t* data() const { return data_; }
  // Throws unless [pos, pos + n) lies inside.
  void require(size_t pos, size_t n, const char* what) const;
  template <class T> T load(size_t pos, const char* what) const {
    require(pos, sizeof(T), what);
    T v;
    std::memcpy(&v, data_ + pos, sizeof(T));
    return v;
  }

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

class Vector;

// One table of a flatbuffer.
class Table {
 public:
  Table() = default;
  // The root table of a buffer.
  static Table root(Bytes bytes);
  // The table at `pos` (its soffset_t).
  static Table at(Bytes bytes, size_t pos);

  bool has(int field) const { return field_pos(field) != 0; }
  template <class T> T scalar(int field, T fallback) const {
    const size_t p = field_pos(field, sizeof(T));
    return p ? bytes_.load<T>(p, "table scalar") : fallback;
  }
  // A child table; throws naming `what` when it is absent.
  Table table(int field, const char* what) const;
  std::string_view string(int field) const;  // "" when absent
  Vector vector(int field) const;            // empty when absent

 private:
  friend class Vector;
  // Position of the field's inline value (0 when absent); checks `width` bytes fit the table.
  size_t field_pos(int field, size_t width = 4) const;
  size_t deref(size_t pos) const;  // the target of the uoffset_t at pos

  Bytes bytes_;
  size_t pos_ = 0;
  size_t vtable_ = 0;
  size_t vtable_size_ = 0;
  size_t inline_size_ = 0;
};

// A vector of tables, strings, scalars or structs.
class Vector {
 public:
  Vector() = default;
  Vector(Bytes bytes, size_t pos);  // pos: the uint32 count
  size_t size() const { return size_; }
  // Element access; the element width is checked against the buffer when the vector is used so.
  Table table(size_t i) const;
  std::string_view string(size_t i) const;
  template <class T> T scalar(size_t i) const { return bytes_.load<T>(element(i, sizeof(T)), "vector element"); }
  // Field `offset` (of type T) of struct element i of a vector of `struct_size`-byte structs.
  template <class T> T struct_field(size_t i, size_t struct_size, size_t offset) const {
    return bytes_.load<T>(element(i, struct_size) + offset, "struct field");
  }

 private:
  size_t element(size_t i, size_t width) const;
  Bytes bytes_;
  size_t start_ = 0;  // first element
  size_t size_ = 0;
};

// The string at `pos` (its uint32 length).
std::string_view string_at(Bytes bytes, size_t pos);

// ---------------------------------------------------------------------------------------------
// Writing.

class TableBuilder {
 public:
  template <class T> TableBuilder& add(int field, T value) {
    Scalar s{field, std::string(sizeof(T), '\0')};
    std::memcpy(s.bytes.data(), &value, sizeof(T));
    scalars_.push_back(std::move(s));
    return *this;
  }
  TableBuilder& add_table(int field, TableBuilder child);
  TableBuilder& add_string(int field, std::string text);
  TableBuilder& add_tables(int field, std::vector<TableBuilder> children);
  TableBuilder& add_strings(int field, std::vector<std::string> texts);
  // A vector of `count` structs of `struct_size` bytes each (`bytes`, count * struct_size long),
  // aligned to `align`.
  TableBuilder& add_structs(int field, std::string bytes, size_t count, size_t align);

  // The buffer with this table as its root.
  std::string finish() const;

 private:
  struct Scalar {
    int field;
    std::string bytes;  // little-endian value, 1 / 2 / 4 / 8 bytes
  };
  struct Child;  // a table, a string or a vector (defined in the .cpp)
  struct Writer;
  std::vector<Scalar> scalars_;
  std::vector<std::shared_ptr<Child>> children_;
};

}  // namespace flexmap::io::flatbuffer
