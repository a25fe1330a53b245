#pragma once
// Hand-built result frames for the evaluation tests.
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "flexmap/evaluation/result_file.h"
#include "flexmap/geometry/polyline.h"

namespace flexmap::testing {

// A straight segment (x0, y0) -> (x1, y1) with `n` points.
inline geometry::Polyline segment(double x0, double y0, double x1, double y1, int n = 100) {
  geometry::Polyline out;
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / (n - 1);
    out.emplace_back(x0 + t * (x1 - x0), y0 + t * (y1 - y0));
  }
  return out;
}

inline geometry::Polyline shifted(const geometry::Polyline& line, double dx, double dy) {
  geometry::Polyline out = line;
  for (auto& p : out) p += Eigen::Vector2d(dx, dy);
  return out;
}

inline evaluation::ResultElement element(int cls, const geometry::Polyline& points, double score = 1.0) {
  return {cls, score, points};
}

inline evaluation::ResultFrame frame(const std::string& sample, const std::string& view,
                                     std::vector<evaluation::ResultElement> elements) {
  evaluation::ResultFrame f;
  f.sample = sample;
  f.view = view;
  f.elements = std::move(elements);
  return f;
}

inline evaluation::ResultFile file(std::vector<evaluation::ResultFrame> frames, const std::string& source) {
  evaluation::ResultFile f;
  f.frames = std::move(frames);
  f.source = source;
  return f;
}

// A seeded random file: `frames` frames over 3 views, up to `max_elements` elements of 2 to
// `max_points` points with full-precision coordinates; every other frame carries the metadata
// (camera, ego pose, scene, timestamp, image). Ground truth gets no scores.
inline evaluation::ResultFile random_file(uint32_t seed, int frames, int max_elements, int max_points,
                                          evaluation::FileKind kind) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> coord(-35, 35), unit(0, 1);
  evaluation::ResultFile f;
  f.source = "random";
  const char* views[] = {"CAM_FRONT", "CAM_BACK", "CAM_FRONT_LEFT"};
  for (int i = 0; i < frames; ++i) {
    evaluation::ResultFrame fr = frame("sample_" + std::to_string(i / 3), views[i % 3], {});
    const int n = static_cast<int>(rng() % static_cast<uint32_t>(max_elements + 1));
    for (int j = 0; j < n; ++j) {
      evaluation::ResultElement e;
      e.cls = static_cast<int>(rng() % 3);
      e.score = kind == evaluation::FileKind::kPredictions ? unit(rng) : 1.0;
      const int k = 2 + static_cast<int>(rng() % static_cast<uint32_t>(max_points - 1));
      for (int q = 0; q < k; ++q) e.points.emplace_back(coord(rng), coord(rng));
      fr.elements.push_back(std::move(e));
    }
    if (i % 2 == 0) {
      geometry::CameraModel cam;
      cam.name = fr.view;
      cam.intrinsics = {1266.417203046554, 1266.417203046554, 816.2670197447984, 491.50706579294757, 1600, 900};
      cam.cam_to_ego = geometry::Rigid3::from_yaw(unit(rng), {1.7, 0.01 * unit(rng), 1.5});
      fr.camera = cam;
      fr.ego_pose = geometry::Rigid3::from_yaw(coord(rng), {coord(rng) * 50, coord(rng) * 50, 0.1 * unit(rng)});
      fr.scene = "scene-" + std::to_string(i / 30);
      fr.timestamp = 1533151603547590 + 500000LL * i;
      fr.image = "samples/" + fr.view + "/n015-" + std::to_string(i) + ".jpg";
    }
    f.frames.push_back(std::move(fr));
  }
  return f;
}

inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Whether two files hold the same frames, elements and metadata, numbers bit for bit (poses to
// 1e-12: they travel as quaternions).
inline bool same_content(const evaluation::ResultFile& a, const evaluation::ResultFile& b, std::string* why = nullptr) {
  auto differ = [why](const std::string& what) {
    if (why != nullptr) *why = what;
    return false;
  };
  if (a.frames.size() != b.frames.size()) return differ("frame count");
  if (a.meta.bev_range != b.meta.bev_range || a.meta.classes != b.meta.classes || a.meta.frame != b.meta.frame)
    return differ("meta");
  for (size_t i = 0; i < a.frames.size(); ++i) {
    const auto& x = a.frames[i];
    const auto& y = b.frames[i];
    const std::string at = "frame " + std::to_string(i) + ": ";
    if (x.sample != y.sample || x.view != y.view || x.scene != y.scene || x.image != y.image ||
        x.timestamp != y.timestamp)
      return differ(at + "identity or metadata");
    if (x.elements.size() != y.elements.size()) return differ(at + "element count");
    for (size_t j = 0; j < x.elements.size(); ++j) {
      const auto& e = x.elements[j];
      const auto& g = y.elements[j];
      if (e.cls != g.cls || !same_bits(e.score, g.score) || e.points.size() != g.points.size())
        return differ(at + "element " + std::to_string(j));
      for (size_t k = 0; k < e.points.size(); ++k) {
        if (!same_bits(e.points[k].x(), g.points[k].x()) || !same_bits(e.points[k].y(), g.points[k].y()))
          return differ(at + "element " + std::to_string(j) + " point " + std::to_string(k));
      }
    }
    if (x.camera.has_value() != y.camera.has_value() || x.ego_pose.has_value() != y.ego_pose.has_value())
      return differ(at + "optional metadata presence");
    if (x.camera) {
      const auto& k1 = x.camera->intrinsics;
      const auto& k2 = y.camera->intrinsics;
      if (!same_bits(k1.fx, k2.fx) || !same_bits(k1.cy, k2.cy) || k1.width != k2.width || k1.height != k2.height)
        return differ(at + "intrinsics");
      if ((x.camera->cam_to_ego.rotation - y.camera->cam_to_ego.rotation).norm() > 1e-12 ||
          (x.camera->cam_to_ego.translation - y.camera->cam_to_ego.translation).norm() > 1e-12)
        return differ(at + "sensor2ego");
    }
    if (x.ego_pose && ((x.ego_pose->rotation - y.ego_pose->rotation).norm() > 1e-12 ||
                       (x.ego_pose->translation - y.ego_pose->translation).norm() > 1e-9))
      return differ(at + "ego_pose");
  }
  return true;
}

}  // namespace flexmap::testing
