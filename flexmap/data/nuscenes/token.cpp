#include "flexmap/data/nuscenes/token.h"

namespace flexmap::data::nuscenes {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

std::optional<Token> Token::parse(std::string_view text) {
  Token t;
  if (text.empty()) return t;
  if (text.size() != 32) return std::nullopt;
  for (size_t i = 0; i < 32; ++i) {
    const int v = hex_value(text[i]);
    if (v < 0) return std::nullopt;
    uint64_t& word = i < 16 ? t.hi : t.lo;
    word = (word << 4) | static_cast<uint64_t>(v);
  }
  t.valid = true;
  return t;
}

std::string Token::str() const {
  if (!valid) return "";
  static const char* digits = "0123456789abcdef";
  std::string out(32, '0');
  for (int i = 0; i < 16; ++i) {
    out[static_cast<size_t>(i)] = digits[(hi >> (60 - 4 * i)) & 0xf];
    out[static_cast<size_t>(16 + i)] = digits[(lo >> (60 - 4 * i)) & 0xf];
  }
  return out;
}

}  // namespace flexmap::data::nuscenes
