#pragma once
// Chamfer distance between two resampled elements (docs/design.md section 4): the mean of the two
// directed mean nearest-point distances, m:
//   CD(A, B) = 0.5 * (mean_{a in A} min_{b in B} |a - b| + mean_{b in B} min_{a in A} |a - b|).
// Points are stored as float x / y arrays (differences are taken directly, so the error is ~1e-6 m
// for coordinates within +-100 m) and each pair costs |A| * |B| squared distances plus |A| + |B|
// square roots. The matrix over a frame's predictions x GT prunes pairs by bounding boxes: the
// distance between the boxes is a lower bound of every point distance, hence of CD, so a pair whose
// boxes are farther apart than `prune_distance` gets +inf (it can be no TP at any threshold).
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "flexmap/geometry/polyline.h"

namespace flexmap::evaluation {

struct PointSet {
  Eigen::ArrayXf x, y;  // [P]
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;
};

PointSet make_point_set(const geometry::Polyline& points);

// Euclidean distance between the bounding boxes of a and b (0 when they overlap), m.
double box_gap(const PointSet& a, const PointSet& b);

// CD(a, b), m. Both need >= 1 point.
double chamfer_distance(const PointSet& a, const PointSet& b);

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// [preds.size(), gts.size()] Chamfer distances; +inf where box_gap > prune_distance
// (prune_distance = +inf disables pruning).
Eigen::MatrixXd chamfer_matrix(const std::vector<const PointSet*>& preds, const std::vector<const PointSet*>& gts,
                               double prune_distance = kInfinity);

}  // namespace flexmap::evaluation
