#include "flexmap/data/gt_cache.h"

#include <cstring>
#include <filesystem>
#include <fstream>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"

namespace flexmap::data {
namespace {

constexpr char kMagic[8] = {'F', 'M', 'G', 'T', 'C', 'A', 'C', 'H'};
constexpr size_t kElementBytes = 1 + 1 + 4 + 8 + 8;
constexpr size_t kHeaderBytes = 8 + 4 + 8 + 8 + 8 + 8 + 8;

template <class T> void put(std::string& out, const T& v) { out.append(reinterpret_cast<const char*>(&v), sizeof(v)); }

// Bounds-checked reading of a byte buffer.
class Reader {
 public:
  Reader(const std::string& bytes) : p_(bytes.data()), end_(bytes.data() + bytes.size()) {}
  template <class T> bool get(T& v) {
    if (static_cast<size_t>(end_ - p_) < sizeof(T)) return false;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return true;
  }
  size_t left() const { return static_cast<size_t>(end_ - p_); }
  const char* position() const { return p_; }

 private:
  const char* p_;
  const char* end_;
};

}  // namespace

StampHasher& StampHasher::add(const void* data, size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h_ = (h_ ^ p[i]) * 0x100000001b3ull;
  return *this;
}

void GtCache::add(const std::vector<geometry::MapElement>& elements) {
  for (const auto& e : elements) {
    Element c;
    c.cls = static_cast<uint8_t>(e.cls);
    c.area = e.area ? 1 : 0;
    c.source = e.source;
    c.first_point = xy_.size() / 2;
    c.num_points = e.points.size();
    for (const auto& p : e.points) {
      xy_.push_back(p.x());
      xy_.push_back(p.y());
    }
    elements_.push_back(c);
  }
  sample_begin_.push_back(elements_.size());
}

std::vector<geometry::MapElement> GtCache::elements(int64_t sample) const {
  if (sample < 0 || sample >= size()) {
    throw input_error("GT cache",
                      "sample " + std::to_string(sample) + " out of range [0, " + std::to_string(size()) + ")");
  }
  std::vector<geometry::MapElement> out;
  for (uint64_t i = sample_begin_[static_cast<size_t>(sample)]; i < sample_begin_[static_cast<size_t>(sample) + 1];
       ++i) {
    const Element& c = elements_[i];
    geometry::MapElement e;
    e.cls = c.cls;
    e.area = c.area != 0;
    e.source = c.source;
    e.points.reserve(c.num_points);
    for (uint64_t k = 0; k < c.num_points; ++k) {
      e.points.emplace_back(xy_[2 * (c.first_point + k)], xy_[2 * (c.first_point + k) + 1]);
    }
    out.push_back(std::move(e));
  }
  return out;
}

void GtCache::write(const std::string& path, const GtCacheStamp& stamp) const {
  std::string out;
  out.reserve(kHeaderBytes + sample_begin_.size() * 8 + elements_.size() * kElementBytes + xy_.size() * 8 + 8);
  out.append(kMagic, 8);
  put(out, kGtCacheFormatVersion);
  put(out, stamp.settings_hash);
  put(out, stamp.dataset_hash);
  put(out, static_cast<uint64_t>(size()));
  put(out, static_cast<uint64_t>(elements_.size()));
  put(out, static_cast<uint64_t>(xy_.size() / 2));
  for (const uint64_t b : sample_begin_) put(out, b);
  for (const Element& e : elements_) {
    put(out, e.cls);
    put(out, e.area);
    put(out, e.source);
    put(out, e.first_point);
    put(out, e.num_points);
  }
  out.append(reinterpret_cast<const char*>(xy_.data()), xy_.size() * sizeof(double));
  put(out, StampHasher().add(out.data(), out.size()).digest());
  write_file_atomic(path, out);
}

std::optional<GtCache> GtCache::read(const std::string& path, const GtCacheStamp& stamp, std::string& why) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    why = "no GT cache yet";
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) {
    why = "cannot read it";
    return std::nullopt;
  }
  Reader r(bytes);
  char magic[8];
  for (char& c : magic) r.get(c);
  if (bytes.size() < kHeaderBytes + 16 || std::memcmp(magic, kMagic, 8) != 0) {
    why = "not a FlexMap GT cache";
    return std::nullopt;
  }
  uint32_t version = 0;
  GtCacheStamp found;
  uint64_t samples = 0, elements = 0, points = 0;
  r.get(version), r.get(found.settings_hash), r.get(found.dataset_hash);
  r.get(samples), r.get(elements), r.get(points);
  if (version != kGtCacheFormatVersion) {
    why = "format version " + std::to_string(version) + ", this build writes " + std::to_string(kGtCacheFormatVersion);
    return std::nullopt;
  }
  if (found.settings_hash != stamp.settings_hash) {
    why = "made with other GT settings (data.gt.patch_size or the extraction code changed)";
    return std::nullopt;
  }
  if (found.dataset_hash != stamp.dataset_hash) {
    why = "made for other samples (another split, version, map files or table content)";
    return std::nullopt;
  }
  // Every count is bounded by the bytes left before anything is allocated.
  const size_t left = r.left();
  if (samples >= left / 8 || elements > left / kElementBytes || points > left / 16 ||
      (samples + 1) * 8 + elements * kElementBytes + points * 16 + 8 != left) {
    why = "truncated or corrupt (its counts do not match its size)";
    return std::nullopt;
  }
  uint64_t checksum = 0;
  std::memcpy(&checksum, bytes.data() + bytes.size() - 8, 8);
  if (StampHasher().add(bytes.data(), bytes.size() - 8).digest() != checksum) {
    why = "corrupt (checksum mismatch)";
    return std::nullopt;
  }
  GtCache cache;
  cache.sample_begin_.resize(samples + 1);
  for (auto& b : cache.sample_begin_) r.get(b);
  cache.elements_.resize(elements);
  for (auto& e : cache.elements_) {
    r.get(e.cls), r.get(e.area), r.get(e.source), r.get(e.first_point), r.get(e.num_points);
    if (e.cls >= geometry::kNumClasses || e.area > 1 || e.num_points > points ||
        e.first_point > points - e.num_points) {
      why = "corrupt (an element out of range)";
      return std::nullopt;
    }
  }
  if (cache.sample_begin_.front() != 0 || cache.sample_begin_.back() != elements) {
    why = "corrupt (element offsets)";
    return std::nullopt;
  }
  for (size_t i = 1; i < cache.sample_begin_.size(); ++i) {
    if (cache.sample_begin_[i] < cache.sample_begin_[i - 1]) {
      why = "corrupt (element offsets)";
      return std::nullopt;
    }
  }
  cache.xy_.resize(points * 2);
  std::memcpy(cache.xy_.data(), r.position(), points * 16);
  return cache;
}

}  // namespace flexmap::data
