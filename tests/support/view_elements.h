#pragma once
// GT elements of the training tests written in normalised (u, v) coordinates of a bev_range.
#include <utility>
#include <vector>

#include "flexmap/geometry/gt_pipeline.h"

namespace flexmap::testing {

// (u, v) in [0, 1] over range = [x_min, y_min, x_max, y_max] -> a view-frame element in metres.
inline geometry::ViewElement element_uv(int cls, const std::vector<std::pair<double, double>>& uv, bool closed,
                                        const std::vector<double>& range) {
  geometry::ViewElement e;
  e.cls = cls;
  e.closed = closed;
  for (const auto& [u, v] : uv)
    e.points.emplace_back(range[0] + u * (range[2] - range[0]), range[1] + v * (range[3] - range[1]));
  return e;
}

}  // namespace flexmap::testing
