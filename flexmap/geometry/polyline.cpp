#include "flexmap/geometry/polyline.h"

#include <algorithm>
#include <cmath>

#include "flexmap/core/error.h"

namespace flexmap::geometry {

void check_polyline(const Polyline& line, const std::string& context, size_t min_points) {
  if (line.size() < min_points) {
    throw input_error(context, "polyline has " + std::to_string(line.size()) + " points, needs at least " +
                                   std::to_string(min_points));
  }
  for (size_t i = 0; i < line.size(); ++i) {
    if (!line[i].allFinite()) {
      throw input_error(context, "polyline point " + std::to_string(i) + " has a non-finite coordinate");
    }
  }
}

double polyline_length(const Polyline& line) {
  double length = 0;
  for (size_t i = 1; i < line.size(); ++i) length += (line[i] - line[i - 1]).norm();
  return length;
}

bool is_closed(const Polyline& line, double tol) {
  return line.size() >= 4 && (line.front() - line.back()).norm() <= tol;
}

Polyline remove_duplicates(const Polyline& line, double tol) {
  Polyline out;
  out.reserve(line.size());
  for (size_t i = 0; i < line.size(); ++i) {
    const bool last = i + 1 == line.size();
    if (out.empty() || (line[i] - out.back()).norm() > tol) {
      out.push_back(line[i]);
    } else if (last && out.size() > 1) {
      out.back() = line[i];  // keep the exact end point (ring closure)
    }
  }
  return out;
}

Polyline close_ring(const Polyline& ring) {
  Polyline out = ring;
  if (!out.empty() && out.front() != out.back()) out.push_back(out.front());
  return out;
}

double signed_area(const Polyline& ring) {
  if (ring.size() < 3) return 0;
  double twice = 0;
  for (size_t i = 0; i < ring.size(); ++i) {
    const Eigen::Vector2d& a = ring[i];
    const Eigen::Vector2d& b = ring[(i + 1) % ring.size()];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice;
}

Polyline reversed(const Polyline& line) { return Polyline(line.rbegin(), line.rend()); }

Polyline resample_by_length(const Polyline& line, int64_t num_points, const std::string& context) {
  const std::string where = context.empty() ? "resample" : context;
  if (num_points < 2) throw input_error(where, "num_points must be >= 2 (got " + std::to_string(num_points) + ")");
  check_polyline(line, where);
  // Cumulative arc length at each vertex: [K].
  std::vector<double> cum(line.size(), 0.0);
  for (size_t i = 1; i < line.size(); ++i) cum[i] = cum[i - 1] + (line[i] - line[i - 1]).norm();
  const double total = cum.back();
  if (!(total > 0)) throw input_error(where, "polyline has zero length");
  Polyline out;
  out.reserve(static_cast<size_t>(num_points));
  size_t seg = 1;  // current segment [seg - 1, seg]
  for (int64_t k = 0; k < num_points; ++k) {
    if (k == num_points - 1) {
      out.push_back(line.back());
      break;
    }
    const double s = total * static_cast<double>(k) / static_cast<double>(num_points - 1);
    while (seg + 1 < line.size() && cum[seg] < s) ++seg;
    const double seg_len = cum[seg] - cum[seg - 1];
    const double t = seg_len > 0 ? std::clamp((s - cum[seg - 1]) / seg_len, 0.0, 1.0) : 0.0;
    out.push_back(line[seg - 1] + t * (line[seg] - line[seg - 1]));
  }
  return out;
}

Polyline resample_ring(const Polyline& ring, int64_t num_points, const std::string& context) {
  const std::string where = context.empty() ? "resample ring" : context;
  check_polyline(ring, where, 3);
  Polyline closed = close_ring(ring);
  if (closed.size() < 4) throw input_error(where, "ring needs at least 3 distinct vertices");
  return resample_by_length(closed, num_points, where);
}

Polyline transform_points(const Polyline& line, const Eigen::Matrix2d& m) {
  Polyline out;
  out.reserve(line.size());
  for (const auto& p : line) out.push_back(m * p);
  return out;
}

}  // namespace flexmap::geometry
