#pragma once
// Small helpers of the synthetic-world tests.
#include <vector>

#include "flexmap/data/data_options.h"
#include "flexmap/geometry/polyline.h"

namespace flexmap::testing {

// Data options for fast tests: the tiny image size, short scenes.
inline data::DataOptions small_synthetic_options(int64_t seed = 7) {
  data::DataOptions o;
  o.image_size({112, 196});
  o.synthetic().seed(seed).num_train_samples(20).num_val_samples(6).frames_per_scene(5);
  return o;
}

// Even-odd point-in-polygon test (ring closed or not).
inline bool inside_ring(const Eigen::Vector2d& p, const geometry::Polyline& ring) {
  bool in = false;
  const size_t n = ring.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const auto& a = ring[i];
    const auto& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

}  // namespace flexmap::testing
