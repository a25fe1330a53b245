// The GT cache file: round trip, stamps, and a seeded mutation test (truncations, bit flips,
// corrupted counts): every variant is read back as a valid cache or refused with a reason —
// no crash, no read out of bounds (the sanitizer run covers this test), no absurd allocation.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "flexmap/data/gt_cache.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using namespace flexmap::data;
namespace fs = std::filesystem;

namespace {

GtCache sample_cache() {
  GtCache c;
  for (int s = 0; s < 5; ++s) {
    std::vector<geometry::MapElement> elements;
    for (int e = 0; e < s; ++e) {
      geometry::MapElement m;
      m.cls = e % 3;
      m.area = m.cls == geometry::kPedCrossing;
      m.source = e - 1;
      for (int k = 0; k < 3 + e; ++k) m.points.emplace_back(s + 0.25 * k, -e * 1.5 + k);
      elements.push_back(m);
    }
    c.add(elements);
  }
  return c;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST_CASE("the GT cache round-trips and checks its stamp", "[data]") {
  const std::string dir = testing::temp_dir("gt_cache");
  const std::string path = dir + "/gt.bin";
  const GtCache c = sample_cache();
  const GtCacheStamp stamp{11, 22};
  c.write(path, stamp);
  std::string why;
  const auto back = GtCache::read(path, stamp, why);
  REQUIRE(back);
  REQUIRE(back->size() == 5);
  CHECK(back->num_elements() == c.num_elements());
  for (int s = 0; s < 5; ++s) {
    const auto a = c.elements(s), b = back->elements(s);
    REQUIRE(a.size() == b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      CHECK(a[i].cls == b[i].cls);
      CHECK(a[i].area == b[i].area);
      CHECK(a[i].source == b[i].source);
      CHECK(a[i].points == b[i].points);
    }
  }
  CHECK_FALSE(GtCache::read(path, {12, 22}, why));
  CHECK(why.find("other GT settings") != std::string::npos);
  CHECK_FALSE(GtCache::read(path, {11, 23}, why));
  CHECK(why.find("other samples") != std::string::npos);
  CHECK_FALSE(GtCache::read(dir + "/none.bin", stamp, why));
  CHECK(why == "no GT cache yet");
  CHECK_THROWS_WITH(c.elements(5), Catch::Contains("out of range"));
  fs::remove_all(dir);
}

TEST_CASE("seeded mutations of a GT cache are refused or read, never crash", "[data][mutation]") {
  const std::string dir = testing::temp_dir("gt_cache_mutation");
  const std::string path = dir + "/gt.bin";
  const GtCacheStamp stamp{1, 2};
  sample_cache().write(path, stamp);
  const std::string original = read_bytes(path);
  std::mt19937_64 rng(20261217);
  int refused = 0, read = 0;
  const std::string mutant = dir + "/mutant.bin";
  for (int i = 0; i < 3000; ++i) {
    std::string bytes = original;
    switch (i % 4) {
      case 0:  // truncation
        bytes.resize(rng() % bytes.size());
        break;
      case 1:  // bit flips
        for (int k = 0, n = 1 + static_cast<int>(rng() % 4); k < n; ++k)
          bytes[rng() % bytes.size()] ^= static_cast<char>(1 << (rng() % 8));
        break;
      case 2: {  // a count or offset field set to a large or random value (then the checksum fixed, so the checks
                 // behind it run)
        const size_t at = 8 + 4 + 16 + 8 * (rng() % 6);
        const uint64_t v = (rng() % 2) ? ~uint64_t{0} - rng() % 5 : rng() % 200;
        std::memcpy(&bytes[std::min(at, bytes.size() - 16)], &v, 8);
        const uint64_t sum = StampHasher().add(bytes.data(), bytes.size() - 8).digest();
        std::memcpy(&bytes[bytes.size() - 8], &sum, 8);
        break;
      }
      default: {  // a random byte run inserted
        const size_t at = rng() % bytes.size();
        bytes.insert(at, std::string(1 + rng() % 9, static_cast<char>(rng())));
      }
    }
    std::ofstream(mutant, std::ios::binary | std::ios::trunc) << bytes;
    std::string why;
    const auto c = GtCache::read(mutant, stamp, why);
    if (!c) {
      CHECK(!why.empty());
      ++refused;
      continue;
    }
    ++read;
    for (int64_t s = 0; s < c->size(); ++s) (void)c->elements(s);
  }
  INFO("refused " << refused << ", read " << read);
  CHECK(refused > 2500);
  fs::remove_all(dir);
}
