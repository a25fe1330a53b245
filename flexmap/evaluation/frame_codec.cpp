#include "flexmap/evaluation/frame_codec.h"

#include <cstring>
#include <type_traits>

#include "flexmap/core/error.h"

namespace flexmap::evaluation {
namespace {

constexpr uint32_t kMagic = 0x464d4652;  // "FMFR"

class Writer {
 public:
  template <class T> void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void text(const std::string& s) {
    pod<uint64_t>(s.size());
    out += s;
  }
  void rigid(const geometry::Rigid3& r) {
    for (int i = 0; i < 9; ++i) pod(r.rotation.data()[i]);
    for (int i = 0; i < 3; ++i) pod(r.translation[i]);
  }
  std::string out;
};

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& source) : bytes_(bytes), source_(source) {}
  template <class T> T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string text() {
    const auto n = pod<uint64_t>();
    need(n);
    std::string s = bytes_.substr(at_, n);
    at_ += n;
    return s;
  }
  geometry::Rigid3 rigid() {
    geometry::Rigid3 r;
    for (int i = 0; i < 9; ++i) r.rotation.data()[i] = pod<double>();
    for (int i = 0; i < 3; ++i) r.translation[i] = pod<double>();
    return r;
  }
  // A count of items of at least `item_bytes` each, bounded by what is left.
  uint64_t count(size_t item_bytes) {
    const auto n = pod<uint64_t>();
    if (n > (bytes_.size() - at_) / item_bytes) fail("a count beyond the data");
    return n;
  }
  bool done() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw input_error(source_, "malformed frame bytes at offset " + std::to_string(at_) + ": " + what);
  }

 private:
  void need(uint64_t n) const {
    if (n > bytes_.size() - at_) fail("truncated");
  }
  const std::string& bytes_;
  const std::string& source_;
  size_t at_ = 0;
};

}  // namespace

std::string encode_frames(const std::vector<ResultFrame>& frames) {
  Writer w;
  w.pod(kMagic);
  w.pod<uint64_t>(frames.size());
  for (const auto& f : frames) {
    w.text(f.sample);
    w.text(f.view);
    w.pod<uint64_t>(f.elements.size());
    for (const auto& e : f.elements) {
      w.pod<int32_t>(e.cls);
      w.pod(e.score);
      w.pod<uint64_t>(e.points.size());
      for (const auto& p : e.points) {
        w.pod(p.x());
        w.pod(p.y());
      }
    }
    w.pod<uint8_t>(f.camera.has_value());
    if (f.camera) {
      w.text(f.camera->name);
      const auto& k = f.camera->intrinsics;
      for (const double v : {k.fx, k.fy, k.cx, k.cy, k.width, k.height}) w.pod(v);
      w.rigid(f.camera->cam_to_ego);
    }
    w.pod<uint8_t>(f.ego_pose.has_value());
    if (f.ego_pose) w.rigid(*f.ego_pose);
    w.text(f.scene);
    w.pod<uint8_t>(f.timestamp.has_value());
    if (f.timestamp) w.pod(*f.timestamp);
    w.text(f.image);
  }
  return std::move(w.out);
}

std::vector<ResultFrame> decode_frames(const std::string& bytes, const std::string& source) {
  Reader r(bytes, source);
  if (r.pod<uint32_t>() != kMagic) r.fail("not frame bytes");
  std::vector<ResultFrame> frames(r.count(8 + 8 + 8 + 4));
  for (auto& f : frames) {
    f.sample = r.text();
    f.view = r.text();
    f.elements.resize(r.count(4 + 8 + 8));
    for (auto& e : f.elements) {
      e.cls = r.pod<int32_t>();
      e.score = r.pod<double>();
      e.points.resize(r.count(16));
      for (auto& p : e.points) {
        p.x() = r.pod<double>();
        p.y() = r.pod<double>();
      }
    }
    if (r.pod<uint8_t>()) {
      geometry::CameraModel c;
      c.name = r.text();
      auto& k = c.intrinsics;
      for (double* v : {&k.fx, &k.fy, &k.cx, &k.cy, &k.width, &k.height}) *v = r.pod<double>();
      c.cam_to_ego = r.rigid();
      f.camera = c;
    }
    if (r.pod<uint8_t>()) f.ego_pose = r.rigid();
    f.scene = r.text();
    if (r.pod<uint8_t>()) f.timestamp = r.pod<int64_t>();
    f.image = r.text();
  }
  if (!r.done()) r.fail("bytes after the last frame");
  return frames;
}

}  // namespace flexmap::evaluation
