#pragma once
// Catch2 2 (Debian 12) and Catch2 3 (Debian 13 and later) from one test source. Every test file
// includes this header instead of Catch2's own; tests/CMakeLists.txt defines FLEXMAP_CATCH2_MAJOR
// from the Catch2 it found. The tests keep Catch2 2's spellings (unqualified Approx, the string
// matchers Catch::Contains / StartsWith / Matches); under Catch2 3 they are provided here by name
// on top of Catch2 3's own matchers (Catch::Matchers::ContainsSubstring, ...).

#if !defined(FLEXMAP_CATCH2_MAJOR)
#error "FLEXMAP_CATCH2_MAJOR is not defined: build the tests through tests/CMakeLists.txt"
#elif FLEXMAP_CATCH2_MAJOR >= 3

#include <catch2/catch_all.hpp>
#include <string>

using Catch::Approx;

namespace Catch {
inline auto Contains(const std::string& text, CaseSensitive cs = CaseSensitive::Yes) {
  return Matchers::ContainsSubstring(text, cs);
}
using Matchers::Matches;
using Matchers::StartsWith;
}  // namespace Catch

#elif FLEXMAP_CATCH2_MAJOR == 2

#include <catch2/catch.hpp>

#else
#error "FLEXMAP_CATCH2_MAJOR must be 2 or 3"
#endif
