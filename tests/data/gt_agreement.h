#pragma once
// How far the GT of one side (a reader) lies from the other's (the generator), per class.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "flexmap/geometry/gt_pipeline.h"
#include "nuscenes_test_support.h"

namespace flexmap::testing {

// Distances from the points of class-`cls` elements of `a` to the class-`cls` elements of `b`.
struct Agreement {
  int64_t points = 0, over = 0;  // points compared, points farther than the tolerance
  double worst = 0;
};
inline void class_distance(const std::vector<geometry::ViewElement>& a, const std::vector<geometry::ViewElement>& b,
                           int cls, double tol, Agreement& out) {
  for (const auto& e : a) {
    if (e.cls != cls) continue;
    for (const auto& p : e.points) {
      double best = 1e9;
      for (const auto& f : b) {
        if (f.cls == cls) best = std::min(best, directed_distance({p}, f.points));
      }
      out.points += 1;
      out.over += best > tol ? 1 : 0;
      out.worst = std::max(out.worst, best);
    }
  }
}

}  // namespace flexmap::testing
