#include <cmath>
#include <memory>

#include "flexmap/core/memory_usage.h"
#include "support/catch.h"

TEST_CASE("resident memory and its peak follow a touched allocation", "[core][memory]") {
  const double before = flexmap::resident_mib();
  REQUIRE(before > 0);
  CHECK(flexmap::peak_resident_mib() >= before);
  constexpr size_t kMib = 128;
  {
    std::unique_ptr<char[]> block(new char[kMib << 20]);
    // Touched page by page through a volatile pointer: resident, and an allocation the compiler
    // cannot elide (GCC 16 removed a new + memset + delete whose bytes nobody read).
    volatile char* bytes = block.get();
    for (size_t i = 0; i < (kMib << 20); i += 4096) bytes[i] = 1;
    CHECK(flexmap::resident_mib() >= before + 0.9 * kMib);
    CHECK(flexmap::peak_resident_mib() >= before + 0.9 * kMib);
    // The same peak in GiB (within what one page more between the two reads can add).
    CHECK(std::abs(flexmap::peak_resident_gib() * 1024.0 - flexmap::peak_resident_mib()) <= 1.0);
  }
  // A new peak period starts at what is resident now (the allocator may keep the freed block).
  if (flexmap::reset_peak_resident()) {
    CHECK(flexmap::peak_resident_mib() <= flexmap::resident_mib() + 8);
  } else {
    WARN("/proc/self/clear_refs refused the reset: the peak period was not checked");
  }
}
