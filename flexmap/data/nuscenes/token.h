#pragma once
// nuScenes tokens: 32 lowercase hex digits, held as 128 bits so that millions of them index cheaply.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace flexmap::data::nuscenes {

struct Token {
  uint64_t hi = 0, lo = 0;
  bool valid = false;  // false: the empty token "" (no prev / next)

  // "" -> the empty token; 32 hex digits (either case) -> the token; anything else -> nullopt.
  static std::optional<Token> parse(std::string_view text);
  std::string str() const;  // 32 lowercase hex digits, "" for the empty token
  bool empty() const { return !valid; }
  bool operator==(const Token& o) const { return hi == o.hi && lo == o.lo && valid == o.valid; }
  bool operator!=(const Token& o) const { return !(*this == o); }
  bool operator<(const Token& o) const { return hi != o.hi ? hi < o.hi : lo != o.lo ? lo < o.lo : valid < o.valid; }
};

struct TokenHash {
  size_t operator()(const Token& t) const { return static_cast<size_t>(t.hi * 0x9e3779b97f4a7c15ull ^ t.lo); }
};

}  // namespace flexmap::data::nuscenes
