#pragma once
// A validating pull parser over one contiguous piece of JSON text (RFC 8259): the caller walks the
// values it expects and skips the rest, so no DOM is built. Every syntax problem throws
// json::SyntaxError with the absolute byte offset (base_offset + position in the text); whoever
// knows the source turns it into a flexmap::Error with line and column (json_stream.h).
#include <cstdint>
#include <exception>
#include <string>
#include <string_view>

#include "flexmap/io/json/json_number.h"

namespace flexmap::io::json {

struct SyntaxError : std::exception {
  SyntaxError(uint64_t offset, std::string message) : offset(offset), message(std::move(message)) {}
  const char* what() const noexcept override { return message.c_str(); }
  uint64_t offset;      // absolute byte offset of the problem
  std::string message;  // e.g. "expected ',' or ']'"
};

enum class Type { kNull, kBoolean, kNumber, kString, kArray, kObject };
// "null", "boolean", "number", "string", "array", "object" (the words nlohmann's type_name() uses).
const char* type_name(Type type);

// Containers nested deeper than this are a syntax error (a guard against stack exhaustion).
constexpr int kMaxDepth = 128;

class Cursor {
 public:
  explicit Cursor(std::string_view text, uint64_t base_offset = 0)
      : begin_(text.data()), p_(text.data()), end_(text.data() + text.size()), base_(base_offset) {}

  // The type of the next value (after whitespace); a syntax error if no value starts there.
  Type peek_type();
  // True when only whitespace is left.
  bool at_end();

  // Objects: begin_object() consumes '{'; then `for (bool first = true; next_key(first, key);)`
  // reads one key per member (commas and ':' handled) until the closing '}'.
  void begin_object();
  bool next_key(bool& first, std::string& key);
  // Arrays: begin_array() consumes '['; then `for (bool first = true; next_element(first);)`.
  void begin_array();
  bool next_element(bool& first);

  std::string read_string();
  Number read_number();
  bool read_bool();
  void read_null();
  // Skips one value of any type, validating it; returns its text.
  std::string_view skip_value();
  // The fast path for a point: "[x, y]" with two numbers -> true, cursor after it; anything else
  // -> false with the cursor unchanged (the caller re-reads it to word the error).
  bool try_read_pair(double& x, double& y);

  uint64_t offset() const { return base_ + static_cast<uint64_t>(p_ - begin_); }
  [[noreturn]] void fail(const std::string& message) const { fail_at(p_, message); }

 private:
  void skip_ws() {
    while (p_ != end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
  }
  [[noreturn]] void fail_at(const char* at, const std::string& message) const;
  void expect(char c, const char* message);
  void skip_value(int depth);

  const char* begin_;
  const char* p_;
  const char* end_;
  uint64_t base_;
};

// Appends the UTF-8 text of a JSON string literal's content with escapes (RFC 8259 section 7).
void append_escaped(std::string& out, std::string_view text);
// True when `text` is well-formed UTF-8.
bool valid_utf8(std::string_view text);

}  // namespace flexmap::io::json
