#pragma once
// Hand-built result frames for the evaluation tests.
#include <string>
#include <vector>

#include "flexmap/eval/result_file.h"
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

inline eval::ResultElement element(int cls, const geometry::Polyline& points, double score = 1.0) {
  return {cls, score, points};
}

inline eval::ResultFrame frame(const std::string& sample, const std::string& view,
                               std::vector<eval::ResultElement> elements) {
  eval::ResultFrame f;
  f.sample = sample;
  f.view = view;
  f.elements = std::move(elements);
  return f;
}

inline eval::ResultFile file(std::vector<eval::ResultFrame> frames, const std::string& source) {
  eval::ResultFile f;
  f.frames = std::move(frames);
  f.source = source;
  return f;
}

}  // namespace flexmap::testing
