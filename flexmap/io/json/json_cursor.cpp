#include "flexmap/io/json/json_cursor.h"

#include <cstring>

namespace flexmap::io::json {

namespace {

inline bool is_ws(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

void append_utf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

// Length of the well-formed UTF-8 sequence at p (lead byte >= 0x80), 0 if malformed (RFC 3629).
size_t utf8_length(const unsigned char* p, const unsigned char* end) {
  const unsigned char c = p[0];
  size_t n = 0;
  uint32_t lo = 0x80, hi = 0xBF;  // the range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;  // no surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (static_cast<size_t>(end - p) < n) return 0;
  if (p[1] < lo || p[1] > hi) return 0;
  for (size_t i = 2; i < n; ++i) {
    if (p[i] < 0x80 || p[i] > 0xBF) return 0;
  }
  return n;
}

}  // namespace

const char* type_name(Type type) {
  switch (type) {
    case Type::kNull:
      return "null";
    case Type::kBoolean:
      return "boolean";
    case Type::kNumber:
      return "number";
    case Type::kString:
      return "string";
    case Type::kArray:
      return "array";
    case Type::kObject:
      return "object";
  }
  return "?";
}

bool valid_utf8(std::string_view text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const auto* end = p + text.size();
  while (p != end) {
    if (*p < 0x80) {
      ++p;
      continue;
    }
    const size_t n = utf8_length(p, end);
    if (n == 0) return false;
    p += n;
  }
  return true;
}

void append_escaped(std::string& out, std::string_view text) {
  static const char* hex = "0123456789abcdef";
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += "\\u00";
          out += hex[(c >> 4) & 0xF];
          out += hex[c & 0xF];
        } else {
          out += c;
        }
    }
  }
}

void Cursor::fail_at(const char* at, const std::string& message) const {
  throw SyntaxError(base_ + static_cast<uint64_t>(at - begin_), message);
}

void Cursor::expect(char c, const char* message) {
  skip_ws();
  if (p_ == end_ || *p_ != c) fail(p_ == end_ ? std::string("unexpected end of input; ") + message : message);
  ++p_;
}

Type Cursor::peek_type() {
  skip_ws();
  if (p_ == end_) fail("unexpected end of input; expected a value");
  switch (*p_) {
    case '{':
      return Type::kObject;
    case '[':
      return Type::kArray;
    case '"':
      return Type::kString;
    case 't':
    case 'f':
      return Type::kBoolean;
    case 'n':
      return Type::kNull;
    default:
      if (*p_ == '-' || (*p_ >= '0' && *p_ <= '9')) return Type::kNumber;
  }
  fail(std::string("unexpected character '") + (static_cast<unsigned char>(*p_) < 0x20 ? '?' : *p_) +
       "'; expected a value");
}

bool Cursor::at_end() {
  skip_ws();
  return p_ == end_;
}

void Cursor::begin_object() { expect('{', "expected '{'"); }
void Cursor::begin_array() { expect('[', "expected '['"); }

bool Cursor::next_key(bool& first, std::string& key) {
  skip_ws();
  if (p_ == end_) fail("unexpected end of input; expected a key or '}'");
  if (*p_ == '}') {
    ++p_;
    return false;
  }
  if (!first) {
    if (*p_ != ',') fail("expected ',' or '}' after an object member");
    ++p_;
    skip_ws();
  }
  first = false;
  if (p_ == end_ || *p_ != '"')
    fail(p_ == end_ ? "unexpected end of input; expected a key" : "expected a key (a string)");
  key = read_string();
  expect(':', "expected ':' after an object key");
  return true;
}

bool Cursor::next_element(bool& first) {
  skip_ws();
  if (p_ == end_) fail("unexpected end of input; expected a value or ']'");
  if (*p_ == ']') {
    ++p_;
    return false;
  }
  if (!first) {
    if (*p_ != ',') fail("expected ',' or ']' after an array element");
    ++p_;
    skip_ws();
    if (p_ != end_ && *p_ == ']') fail("expected a value after ','");
  }
  first = false;
  return true;
}

std::string Cursor::read_string() {
  skip_ws();
  if (p_ == end_ || *p_ != '"') fail("expected a string");
  ++p_;
  std::string out;
  for (;;) {
    const char* run = p_;
    while (p_ != end_ && *p_ != '"' && *p_ != '\\' && static_cast<unsigned char>(*p_) >= 0x20 &&
           static_cast<unsigned char>(*p_) < 0x80)
      ++p_;
    out.append(run, p_);
    if (p_ == end_) fail("unexpected end of input inside a string");
    const auto c = static_cast<unsigned char>(*p_);
    if (c == '"') {
      ++p_;
      return out;
    }
    if (c < 0x20) fail("control character inside a string (must be escaped)");
    if (c >= 0x80) {
      const size_t n =
          utf8_length(reinterpret_cast<const unsigned char*>(p_), reinterpret_cast<const unsigned char*>(end_));
      if (n == 0) fail("invalid UTF-8 inside a string");
      out.append(p_, n);
      p_ += n;
      continue;
    }
    // A backslash escape.
    if (++p_ == end_) fail("unexpected end of input inside a string");
    const char e = *p_++;
    switch (e) {
      case '"':
        out += '"';
        break;
      case '\\':
        out += '\\';
        break;
      case '/':
        out += '/';
        break;
      case 'b':
        out += '\b';
        break;
      case 'f':
        out += '\f';
        break;
      case 'n':
        out += '\n';
        break;
      case 'r':
        out += '\r';
        break;
      case 't':
        out += '\t';
        break;
      case 'u': {
        auto hex4 = [this]() -> uint32_t {
          if (end_ - p_ < 4) fail("unexpected end of input in a \\u escape");
          uint32_t v = 0;
          for (int i = 0; i < 4; ++i) {
            const int h = hex_value(p_[i]);
            if (h < 0) fail("invalid \\u escape (expected 4 hex digits)");
            v = v * 16 + static_cast<uint32_t>(h);
          }
          p_ += 4;
          return v;
        };
        uint32_t cp = hex4();
        if (cp >= 0xDC00 && cp <= 0xDFFF) fail("lone low surrogate in a \\u escape");
        if (cp >= 0xD800 && cp <= 0xDBFF) {
          if (end_ - p_ < 2 || p_[0] != '\\' || p_[1] != 'u') fail("high surrogate without its low half");
          p_ += 2;
          const uint32_t lo = hex4();
          if (lo < 0xDC00 || lo > 0xDFFF) fail("high surrogate without its low half");
          cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
        }
        append_utf8(out, cp);
        break;
      }
      default:
        fail_at(p_ - 1, "invalid escape in a string");
    }
  }
}

Number Cursor::read_number() {
  skip_ws();
  if (p_ == end_) fail("unexpected end of input; expected a number");
  Number n;
  const char* error_at = nullptr;
  const char* error = nullptr;
  const char* q = scan_number(p_, end_, n, &error_at, &error);
  if (q == nullptr) fail_at(error_at, error);
  p_ = q;
  return n;
}

bool Cursor::read_bool() {
  skip_ws();
  if (end_ - p_ >= 4 && std::memcmp(p_, "true", 4) == 0) {
    p_ += 4;
    return true;
  }
  if (end_ - p_ >= 5 && std::memcmp(p_, "false", 5) == 0) {
    p_ += 5;
    return false;
  }
  fail("invalid literal (expected true or false)");
}

void Cursor::read_null() {
  skip_ws();
  if (end_ - p_ >= 4 && std::memcmp(p_, "null", 4) == 0) {
    p_ += 4;
    return;
  }
  fail("invalid literal (expected null)");
}

std::string_view Cursor::skip_value() {
  skip_ws();
  const char* start = p_;
  skip_value(0);
  return {start, static_cast<size_t>(p_ - start)};
}

void Cursor::skip_value(int depth) {
  switch (peek_type()) {
    case Type::kObject: {
      if (depth >= kMaxDepth) fail("nesting deeper than " + std::to_string(kMaxDepth) + " levels");
      begin_object();
      std::string key;
      for (bool first = true; next_key(first, key);) skip_value(depth + 1);
      return;
    }
    case Type::kArray: {
      if (depth >= kMaxDepth) fail("nesting deeper than " + std::to_string(kMaxDepth) + " levels");
      begin_array();
      for (bool first = true; next_element(first);) skip_value(depth + 1);
      return;
    }
    case Type::kString:
      read_string();
      return;
    case Type::kNumber:
      read_number();
      return;
    case Type::kBoolean:
      read_bool();
      return;
    case Type::kNull:
      read_null();
      return;
  }
}

bool Cursor::try_read_pair(double& x, double& y) {
  const char* p = p_;
  auto ws = [&p, this] {
    while (p != end_ && is_ws(*p)) ++p;
  };
  ws();
  if (p == end_ || *p != '[') return false;
  ++p;
  ws();
  if (p == end_ || (p = scan_double(p, end_, x)) == nullptr) return false;
  ws();
  if (p == end_ || *p != ',') return false;
  ++p;
  ws();
  if (p == end_ || (p = scan_double(p, end_, y)) == nullptr) return false;
  ws();
  if (p == end_ || *p != ']') return false;
  p_ = p + 1;
  return true;
}

}  // namespace flexmap::io::json
