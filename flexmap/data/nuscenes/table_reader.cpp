#include "flexmap/data/nuscenes/table_reader.h"

#include <cmath>
#include <filesystem>
#include <set>

#include "flexmap/core/error.h"

namespace flexmap::data::nuscenes {

void RecordReader::fail_here(const std::string& message) const {
  throw io::json::SyntaxError(c_.offset(), "record " + std::to_string(index_) + ": " + message);
}

void RecordReader::fail_field(uint64_t at, const std::string& message) const {
  throw io::json::SyntaxError(at, "record " + std::to_string(index_) + ": field \"" + key_ + "\": " + message);
}

void RecordReader::expect(io::json::Type type, const char* what) {
  const io::json::Type t = c_.peek_type();
  if (t != type) fail_field(c_.offset(), std::string("expected ") + what + ", got " + io::json::type_name(t));
}

Token RecordReader::token() {
  expect(io::json::Type::kString, "a token (a string)");
  const uint64_t at = c_.offset();
  const std::string text = c_.read_string();
  const auto t = Token::parse(text);
  if (!t) fail_field(at, "'" + text.substr(0, 40) + "' is not a token (32 hex digits, or a UUID in a map file)");
  return *t;
}

std::vector<Token> RecordReader::tokens() {
  expect(io::json::Type::kArray, "a list of tokens");
  std::vector<Token> out;
  c_.begin_array();
  for (bool first = true; c_.next_element(first);) out.push_back(token());
  return out;
}

std::string RecordReader::string() {
  expect(io::json::Type::kString, "a string");
  return c_.read_string();
}

int64_t RecordReader::integer() {
  expect(io::json::Type::kNumber, "an integer");
  const uint64_t at = c_.offset();
  const io::json::Number n = c_.read_number();
  if (!n.fits_int64) {
    fail_field(at, "expected an integer");
  }
  return n.integer;
}

bool RecordReader::boolean() {
  expect(io::json::Type::kBoolean, "true or false");
  return c_.read_bool();
}

double RecordReader::number() {
  expect(io::json::Type::kNumber, "a number");
  const uint64_t at = c_.offset();
  const double v = c_.read_number().value;
  if (!std::isfinite(v)) {
    fail_field(at, "not a finite number");
  }
  return v;
}

std::vector<double> RecordReader::numbers(size_t expected) {
  expect(io::json::Type::kArray, "a list of numbers");
  const uint64_t at = c_.offset();
  std::vector<double> out;
  c_.begin_array();
  for (bool first = true; c_.next_element(first);) out.push_back(number());
  if (expected > 0 && out.size() != expected) {
    fail_field(at, "expected " + std::to_string(expected) + " numbers, got " + std::to_string(out.size()));
  }
  return out;
}

std::vector<std::vector<double>> RecordReader::number_rows() {
  expect(io::json::Type::kArray, "a list of lists of numbers");
  std::vector<std::vector<double>> out;
  c_.begin_array();
  for (bool first = true; c_.next_element(first);) out.push_back(numbers(0));
  return out;
}

void RecordReader::require(bool seen, const char* name) const {
  if (!seen)
    throw io::json::SyntaxError(start_, "record " + std::to_string(index_) + ": missing field \"" + name + "\"");
}

void walk_object(io::json::Stream& s, const char* what, const std::function<bool(const std::string& key)>& on_key) {
  if (s.peek() != '{') throw io::json::SyntaxError(s.offset(), std::string("expected ") + what);
  s.expect('{', "expected '{'");
  std::set<std::string> keys;
  for (bool first = true;;) {
    const char c = s.peek();
    if (c == '}') {
      s.expect('}', "expected '}'");
      return;
    }
    if (!first) s.expect(',', c == '\0' ? "unexpected end of input, expected ',' or '}'" : "expected ',' or '}'");
    first = false;
    s.peek();
    const uint64_t at = s.offset();
    const std::string key_text = s.capture_value();
    io::json::Cursor k(key_text, at);
    if (k.peek_type() != io::json::Type::kString) k.fail("expected a key (a string)");
    const std::string key = k.read_string();
    s.expect(':', "expected ':' after an object key");
    if (!keys.insert(key).second) throw io::json::SyntaxError(at, "duplicate key \"" + key + "\"");
    if (!on_key(key)) return;
  }
}

std::string read_string_value(io::json::Stream& s, const char* name) {
  s.peek();
  const uint64_t at = s.offset();
  const std::string text = s.capture_value();
  io::json::Cursor v(text, at);
  if (v.peek_type() != io::json::Type::kString) v.fail(std::string("\"") + name + "\" must be a string");
  return v.read_string();
}

void check_table_exists(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw input_error(path, "missing table (nuScenes v1.0 keeps its tables as <root>/<version>/<table>.json)");
  }
}

void throw_table_error(io::json::Stream& stream, const std::string& path, const io::json::SyntaxError& e) {
  const auto [line, column] = stream.line_column(e.offset);
  throw input_error(path, "line " + std::to_string(line) + ", column " + std::to_string(column) + ": " + e.message);
}

}  // namespace flexmap::data::nuscenes
