#pragma once
// Pieces of the seeded mutation tests (docs/reliability.md): file bytes, one random edit of JSON
// text or of binary data, and the check that a variant ends in success or in a flexmap::Error
// naming the file.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include "flexmap/core/error.h"
#include "support/catch.h"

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
// One binary edit of `bytes` of kind 0..4: a truncation, 1-4 bit flips, an aligned 4- or 8-byte
// word (offsets, lengths, counts) set to an extreme or random value, a run of random bytes
// written over the file, a byte run inserted or removed.
inline std::string mutate_binary(std::string bytes, std::mt19937_64& rng, int kind) {
  auto pos = [&] { return static_cast<size_t>(rng() % bytes.size()); };
  switch (kind) {
    case 0:  // truncation (the tail carries the footer, so cut anywhere)
      bytes.resize(pos());
      break;
    case 1:  // 1-4 bit flips
      for (int k = 0, n = 1 + static_cast<int>(rng() % 4); k < n; ++k)
        bytes[pos()] ^= static_cast<char>(1 << (rng() % 8));
      break;
    case 2: {  // an aligned 4- or 8-byte word (offsets, lengths, counts) set to an extreme or random value
      const size_t width = rng() % 2 ? 8 : 4;
      const size_t at = pos() / width * width;
      if (at + width > bytes.size()) break;
      const uint64_t choices[] = {0, 1, ~uint64_t{0}, uint64_t{1} << 31, uint64_t{1} << 62, rng() % 4096, rng()};
      const uint64_t v = choices[rng() % 7];
      std::memcpy(&bytes[at], &v, width);
      break;
    }
    case 3: {  // a run of random bytes written over the file
      const size_t at = pos(), n = std::min<size_t>(1 + rng() % 32, bytes.size() - at);
      for (size_t i = 0; i < n; ++i) bytes[at + i] = static_cast<char>(rng());
      break;
    }
    default: {  // a byte run inserted or removed (shifts everything behind it)
      const size_t at = pos(), n = 1 + rng() % 16;
      if (rng() % 2) {
        bytes.insert(at, std::string(n, static_cast<char>(rng())));
      } else {
        bytes.erase(at, n);
      }
    }
  }
  return bytes;
}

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
