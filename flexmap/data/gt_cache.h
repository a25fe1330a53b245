#pragma once
// The prepared GT of one split (docs/datasets.md, "GT cache"): per sample the elements of its
// 120 m patch in its ego frame (step 1 of the GT pipeline, the expensive polygon unions); steps
// 2-4 (FOV clip, view rotation, crop, resampling) run per requested camera at load time, so one
// cache serves every camera configuration and both point counts.
//
// File (little-endian, float64 points), written atomically:
//   "FMGTCACH" | u32 format version | u64 settings hash | u64 dataset hash | u64 samples |
//   u64 elements | u64 points | u64 element offset per sample (+1) | per element: u8 class,
//   u8 area, i32 source, u64 first point, u64 point count | f64 x, y per point | u64 checksum
// The settings hash covers what changes the patch elements (patch_size and the extraction code's
// version); the dataset hash the samples (tokens, reference poses, map files' sizes and times). A cache whose
// stamp differs is stale or foreign: read_gt_cache says why, and the reader rebuilds it. Every
// count and offset is checked against the file size before use.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flexmap/geometry/map_elements.h"

namespace flexmap::data {

constexpr uint32_t kGtCacheFormatVersion = 1;

struct GtCacheStamp {
  uint64_t settings_hash = 0;
  uint64_t dataset_hash = 0;
};

class GtCache {
 public:
  GtCache() = default;
  // Appends one sample's patch elements (ego frame).
  void add(const std::vector<geometry::MapElement>& elements);
  int64_t size() const { return static_cast<int64_t>(sample_begin_.size()) - 1; }
  // Sample i's elements. Throws flexmap::Error for an index out of range.
  std::vector<geometry::MapElement> elements(int64_t sample) const;
  int64_t num_elements() const { return static_cast<int64_t>(elements_.size()); }
  int64_t num_points() const { return static_cast<int64_t>(xy_.size() / 2); }

  // Writes the cache atomically. Throws flexmap::Error on I/O failure.
  void write(const std::string& path, const GtCacheStamp& stamp) const;
  // Reads a cache: nullopt with `why` set when the file is missing, stale (another format version
  // or stamp), corrupt or truncated. The file is never trusted: counts are bounded by its size.
  static std::optional<GtCache> read(const std::string& path, const GtCacheStamp& stamp, std::string& why);

 private:
  struct Element {
    uint8_t cls = 0, area = 0;
    int32_t source = -1;
    uint64_t first_point = 0, num_points = 0;
  };
  std::vector<uint64_t> sample_begin_ = {0};
  std::vector<Element> elements_;
  std::vector<double> xy_;
};

// FNV-1a over bytes, for the stamps.
class StampHasher {
 public:
  StampHasher& add(const void* data, size_t size);
  StampHasher& add(const std::string& s) {
    const uint64_t n = s.size();
    add(&n, sizeof(n));
    return add(s.data(), s.size());
  }
  template <class T> StampHasher& value(const T& v) { return add(&v, sizeof(v)); }
  uint64_t digest() const { return h_; }

 private:
  uint64_t h_ = 0xcbf29ce484222325ull;
};

}  // namespace flexmap::data
