#pragma once
// Pieces of the seeded mutation tests (docs/reliability.md): file bytes, one random edit of JSON
// text, and the check that a variant ends in success or in a flexmap::Error naming the file.
#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include <catch2/catch.hpp>

#include "flexmap/core/error.h"

namespace flexmap::testing {

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// One random edit of JSON text.
inline std::string mutate(std::string text, std::mt19937_64& rng) {
  if (text.empty()) return text;
  const size_t at = rng() % text.size();
  switch (rng() % 6) {
    case 0:  // truncation
      text.resize(at);
      break;
    case 1:  // bit flips
      for (int k = 0, n = 1 + static_cast<int>(rng() % 3); k < n; ++k) {
        text[rng() % text.size()] ^= static_cast<char>(1 << (rng() % 8));
      }
      break;
    case 2:  // a cut
      text.erase(at, 1 + rng() % 64);
      break;
    case 3:  // a repeated run (duplicate records, keys, brackets)
      text.insert(at, text.substr(at, 1 + rng() % 200));
      break;
    case 4: {  // a structural character replaced
      static const char kChars[] = "{}[],:\"0-e. ";
      text[at] = kChars[rng() % (sizeof(kChars) - 1)];
      break;
    }
    default: {  // a digit run replaced by an extreme number
      static const char* kNumbers[] = {"1e308", "-1", "99999999999999999999", "0", "1.5", "-0", "1e-320"};
      const size_t d = text.find_first_of("0123456789", at);
      if (d != std::string::npos) text.replace(d, 1, kNumbers[rng() % 7]);
    }
  }
  return text;
}

// Runs `attempt` on a mutant of `path`; returns 1 when it succeeded, 0 when it threw a
// flexmap::Error naming `name`; anything else fails the test.
template <class F> int run_variant(const std::string& name, F&& attempt) {
  try {
    attempt();
    return 1;
  } catch (const Error& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find(name) != std::string::npos);
    return 0;
  }
}

}  // namespace flexmap::testing
