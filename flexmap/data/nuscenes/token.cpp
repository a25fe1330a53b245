#include "flexmap/data/nuscenes/token.h"

namespace flexmap::data::nuscenes {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool is_dash_position(size_t i) { return i == 8 || i == 13 || i == 18 || i == 23; }

}  // namespace

std::optional<Token> Token::parse(std::string_view text) {
  Token t;
  if (text.empty()) return t;
  if (text.size() != 32 && text.size() != 36) return std::nullopt;
  t.dashed = text.size() == 36;
  size_t digit = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    if (t.dashed && is_dash_position(i)) {
      if (text[i] != '-') return std::nullopt;
      continue;
    }
    const int v = hex_value(text[i]);
    if (v < 0) return std::nullopt;
    uint64_t& word = digit < 16 ? t.hi : t.lo;
    word = (word << 4) | static_cast<uint64_t>(v);
    ++digit;
  }
  t.valid = true;
  return t;
}

std::string Token::str() const {
  if (!valid) return "";
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (int i = 0; i < 32; ++i) {
    const uint64_t word = i < 16 ? hi : lo;
    if (dashed && (i == 8 || i == 12 || i == 16 || i == 20)) out.push_back('-');
    out.push_back(digits[(word >> (60 - 4 * (i % 16))) & 0xf]);
  }
  return out;
}

}  // namespace flexmap::data::nuscenes
