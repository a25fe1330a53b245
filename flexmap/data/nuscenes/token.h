#pragma once
// nuScenes tokens, held as 128 bits so that millions of them index cheaply: the v1.0 tables use 32
// hex digits, the map expansion files UUIDs (8-4-4-4-12 hex digits with dashes).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace flexmap::data::nuscenes {

struct Token {
  uint64_t hi = 0, lo = 0;
  bool valid = false;   // false: the empty token "" (no prev / next)
  bool dashed = false;  // written as a UUID (for str() only; not part of the identity)

  // "" -> the empty token; 32 hex digits or a UUID (either case) -> the token; else nullopt.
  static std::optional<Token> parse(std::string_view text);
  std::string str() const;  // lowercase, in the form it was read; "" for the empty token
  bool empty() const { return !valid; }
  bool operator==(const Token& o) const { return hi == o.hi && lo == o.lo && valid == o.valid; }
  bool operator!=(const Token& o) const { return !(*this == o); }
  bool operator<(const Token& o) const { return hi != o.hi ? hi < o.hi : lo != o.lo ? lo < o.lo : valid < o.valid; }
};

struct TokenHash {
  size_t operator()(const Token& t) const { return static_cast<size_t>(t.hi * 0x9e3779b97f4a7c15ull ^ t.lo); }
};

}  // namespace flexmap::data::nuscenes
