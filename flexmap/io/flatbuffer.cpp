#include "flexmap/io/flatbuffer.h"

#include <algorithm>

namespace flexmap::io::flatbuffer {
namespace {

[[noreturn]] void fail(const std::string& message) { throw Error(ErrorKind::kInput, "metadata: " + message); }

}  // namespace

void Bytes::require(size_t pos, size_t n, const char* what) const {
  if (pos > size_ || n > size_ - pos) {
    fail(std::string(what) + " at byte " + std::to_string(pos) + " (+" + std::to_string(n) + ") lies outside the " +
         std::to_string(size_) + "-byte buffer");
  }
}

Table Table::root(Bytes bytes) { return at(bytes, bytes.load<uint32_t>(0, "root offset")); }

Table Table::at(Bytes bytes, size_t pos) {
  Table t;
  t.bytes_ = bytes;
  t.pos_ = pos;
  const int64_t vtable = static_cast<int64_t>(pos) - bytes.load<int32_t>(pos, "table");
  if (vtable < 0) fail("a vtable offset points before the buffer");
  t.vtable_ = static_cast<size_t>(vtable);
  t.vtable_size_ = bytes.load<uint16_t>(t.vtable_, "vtable");
  t.inline_size_ = bytes.load<uint16_t>(t.vtable_ + 2, "vtable");
  if (t.vtable_size_ < 4 || t.vtable_size_ % 2 != 0) fail("a vtable has a bad size " + std::to_string(t.vtable_size_));
  bytes.require(t.vtable_, t.vtable_size_, "vtable");
  if (t.inline_size_ < 4) fail("a table has a bad inline size " + std::to_string(t.inline_size_));
  bytes.require(pos, t.inline_size_, "table");
  return t;
}

size_t Table::field_pos(int field, size_t width) const {
  const size_t entry = 4 + 2 * static_cast<size_t>(field);
  if (bytes_.data() == nullptr || entry + 2 > vtable_size_) return 0;
  const size_t offset = bytes_.load<uint16_t>(vtable_ + entry, "vtable entry");
  if (offset == 0) return 0;
  if (offset < 4 || offset + width > inline_size_) fail("field " + std::to_string(field) + " lies outside its table");
  return pos_ + offset;
}

size_t Table::deref(size_t pos) const {
  const size_t target = pos + bytes_.load<uint32_t>(pos, "offset");
  bytes_.require(target, 4, "offset target");
  return target;
}

Table Table::table(int field, const char* what) const {
  const size_t p = field_pos(field);
  if (!p) fail(std::string(what) + " is missing");
  return at(bytes_, deref(p));
}

std::string_view Table::string(int field) const {
  const size_t p = field_pos(field);
  return p ? string_at(bytes_, deref(p)) : std::string_view();
}

Vector Table::vector(int field) const {
  const size_t p = field_pos(field);
  return p ? Vector(bytes_, deref(p)) : Vector();
}

Vector::Vector(Bytes bytes, size_t pos) : bytes_(bytes), start_(pos + 4), size_(bytes.load<uint32_t>(pos, "vector")) {}

size_t Vector::element(size_t i, size_t width) const {
  if (i >= size_) fail("vector index " + std::to_string(i) + " out of range " + std::to_string(size_));
  const size_t p = start_ + i * width;
  bytes_.require(p, width, "vector element");
  return p;
}

Table Vector::table(size_t i) const {
  const size_t p = element(i, 4);
  const size_t target = p + bytes_.load<uint32_t>(p, "offset");
  return Table::at(bytes_, target);
}

std::string_view Vector::string(size_t i) const {
  const size_t p = element(i, 4);
  return string_at(bytes_, p + bytes_.load<uint32_t>(p, "offset"));
}

std::string_view string_at(Bytes bytes, size_t pos) {
  const uint32_t n = bytes.load<uint32_t>(pos, "string");
  bytes.require(pos + 4, n, "string");
  return {reinterpret_cast<const char*>(bytes.data() + pos + 4), n};
}

// ---------------------------------------------------------------------------------------------

struct TableBuilder::Child {
  enum Kind { kTable, kString, kTables, kStrings, kStructs } kind;
  int field = 0;
  TableBuilder table;
  std::string bytes;  // string text, or struct bytes
  std::vector<TableBuilder> tables;
  std::vector<std::string> strings;
  size_t count = 0, align = 4;
};

struct TableBuilder::Writer {
  std::string out;

  void align(size_t n) { out.resize((out.size() + n - 1) / n * n, '\0'); }
  template <class T> void put(size_t pos, T value) { std::memcpy(&out[pos], &value, sizeof(T)); }
  template <class T> void append(T value) {
    out.resize(out.size() + sizeof(T));
    put(out.size() - sizeof(T), value);
  }
  // Patches the uoffset_t at `at` to point to `target`.
  void link(size_t at, size_t target) { put<uint32_t>(at, static_cast<uint32_t>(target - at)); }

  size_t string(const std::string& text) {
    align(4);
    const size_t pos = out.size();
    append<uint32_t>(static_cast<uint32_t>(text.size()));
    out += text;
    out.push_back('\0');
    return pos;
  }

  size_t table(const TableBuilder& t) {
    struct Slot {
      int field;
      size_t size;
      const std::string* bytes;  // nullptr: an offset to children_[child]
      size_t child;
      size_t offset = 0;
    };
    std::vector<Slot> slots;
    for (const auto& s : t.scalars_) slots.push_back({s.field, s.bytes.size(), &s.bytes, 0});
    for (size_t i = 0; i < t.children_.size(); ++i) slots.push_back({t.children_[i]->field, 4, nullptr, i});
    std::stable_sort(slots.begin(), slots.end(), [](const Slot& a, const Slot& b) { return a.size > b.size; });
    size_t inline_size = 4, max_align = 4;
    int max_field = -1;
    for (auto& s : slots) {
      inline_size = (inline_size + s.size - 1) / s.size * s.size;
      s.offset = inline_size;
      inline_size += s.size;
      max_align = std::max(max_align, s.size);
      max_field = std::max(max_field, s.field);
    }
    // The vtable, then the table, aligned so that every inline value is aligned to its size.
    align(2);
    const size_t vtable = out.size();
    append<uint16_t>(static_cast<uint16_t>(4 + 2 * (max_field + 1)));
    append<uint16_t>(static_cast<uint16_t>(inline_size));
    std::vector<uint16_t> entries(static_cast<size_t>(max_field + 1), 0);
    for (const auto& s : slots) entries[static_cast<size_t>(s.field)] = static_cast<uint16_t>(s.offset);
    for (uint16_t e : entries) append<uint16_t>(e);
    align(max_align);
    const size_t pos = out.size();
    out.resize(pos + inline_size, '\0');
    put<int32_t>(pos, static_cast<int32_t>(pos - vtable));
    for (const auto& s : slots) {
      if (s.bytes) std::memcpy(&out[pos + s.offset], s.bytes->data(), s.size);
    }
    for (const auto& s : slots) {
      if (!s.bytes) link(pos + s.offset, child(*t.children_[s.child]));
    }
    return pos;
  }

  size_t child(const Child& c) {
    switch (c.kind) {
      case Child::kTable:
        return table(c.table);
      case Child::kString:
        return string(c.bytes);
      case Child::kStructs: {
        const size_t a = std::max<size_t>(c.align, 4);
        while ((out.size() + 4) % a != 0) out.push_back('\0');
        const size_t pos = out.size();
        append<uint32_t>(static_cast<uint32_t>(c.count));
        out += c.bytes;
        return pos;
      }
      default: {
        const size_t n = c.kind == Child::kTables ? c.tables.size() : c.strings.size();
        align(4);
        const size_t pos = out.size();
        append<uint32_t>(static_cast<uint32_t>(n));
        out.resize(out.size() + 4 * n, '\0');
        for (size_t i = 0; i < n; ++i) {
          const size_t target = c.kind == Child::kTables ? table(c.tables[i]) : string(c.strings[i]);
          link(pos + 4 + 4 * i, target);
        }
        return pos;
      }
    }
  }
};

TableBuilder& TableBuilder::add_table(int field, TableBuilder child) {
  auto c = std::make_shared<Child>();
  c->kind = Child::kTable;
  c->field = field;
  c->table = std::move(child);
  children_.push_back(std::move(c));
  return *this;
}

TableBuilder& TableBuilder::add_string(int field, std::string text) {
  auto c = std::make_shared<Child>();
  c->kind = Child::kString;
  c->field = field;
  c->bytes = std::move(text);
  children_.push_back(std::move(c));
  return *this;
}

TableBuilder& TableBuilder::add_tables(int field, std::vector<TableBuilder> children) {
  auto c = std::make_shared<Child>();
  c->kind = Child::kTables;
  c->field = field;
  c->tables = std::move(children);
  children_.push_back(std::move(c));
  return *this;
}

TableBuilder& TableBuilder::add_strings(int field, std::vector<std::string> texts) {
  auto c = std::make_shared<Child>();
  c->kind = Child::kStrings;
  c->field = field;
  c->strings = std::move(texts);
  children_.push_back(std::move(c));
  return *this;
}

TableBuilder& TableBuilder::add_structs(int field, std::string bytes, size_t count, size_t align) {
  auto c = std::make_shared<Child>();
  c->kind = Child::kStructs;
  c->field = field;
  c->bytes = std::move(bytes);
  c->count = count;
  c->align = align;
  children_.push_back(std::move(c));
  return *this;
}

std::string TableBuilder::finish() const {
  Writer w;
  w.out.resize(4, '\0');
  w.link(0, w.table(*this));
  w.align(8);
  return std::move(w.out);
}

}  // namespace flexmap::io::flatbuffer
