#include "flexmap/evaluation/chamfer.h"

#include <algorithm>
#include <cmath>

namespace flexmap::evaluation {

PointSet make_point_set(const geometry::Polyline& points) {
  PointSet s;
  const auto n = static_cast<Eigen::Index>(points.size());
  s.x.resize(n);
  s.y.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    s.x[i] = static_cast<float>(points[static_cast<size_t>(i)].x());
    s.y[i] = static_cast<float>(points[static_cast<size_t>(i)].y());
  }
  if (n > 0) {
    s.min_x = s.x.minCoeff();
    s.max_x = s.x.maxCoeff();
    s.min_y = s.y.minCoeff();
    s.max_y = s.y.maxCoeff();
  }
  return s;
}

double box_gap(const PointSet& a, const PointSet& b) {
  const double dx = std::max({0.0f, a.min_x - b.max_x, b.min_x - a.max_x});
  const double dy = std::max({0.0f, a.min_y - b.max_y, b.min_y - a.max_y});
  return std::sqrt(dx * dx + dy * dy);
}

double chamfer_distance(const PointSet& a, const PointSet& b) {
  const Eigen::Index na = a.x.size(), nb = b.x.size();
  // Column minima (for each b, the nearest a), squared.
  Eigen::ArrayXf col_min = Eigen::ArrayXf::Constant(nb, std::numeric_limits<float>::infinity());
  Eigen::ArrayXf d2(nb);
  double sum_a = 0;
  for (Eigen::Index i = 0; i < na; ++i) {
    d2 = (b.x - a.x[i]).square() + (b.y - a.y[i]).square();
    sum_a += std::sqrt(static_cast<double>(d2.minCoeff()));
    col_min = col_min.min(d2);
  }
  const double sum_b = col_min.cast<double>().sqrt().sum();
  return 0.5 * (sum_a / static_cast<double>(na) + sum_b / static_cast<double>(nb));
}

Eigen::MatrixXd chamfer_matrix(const std::vector<const PointSet*>& preds, const std::vector<const PointSet*>& gts,
                               double prune_distance) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(preds.size()), static_cast<Eigen::Index>(gts.size()));
  for (size_t i = 0; i < preds.size(); ++i) {
    for (size_t j = 0; j < gts.size(); ++j) {
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          box_gap(*preds[i], *gts[j]) > prune_distance ? kInfinity : chamfer_distance(*preds[i], *gts[j]);
    }
  }
  return m;
}

}  // namespace flexmap::evaluation
