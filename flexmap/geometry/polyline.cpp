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

namespace {

// True when the path a -> b -> c turns back at b: c lies within `tol` of the line through a and b,
// on the side of b that a is on (the direction reverses).
bool folds_back(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, double tol) {
  const Eigen::Vector2d u = b - a, v = c - b;
  const double length = u.norm();
  if (length == 0) return false;
  const double off_line = std::abs(u.x() * v.y() - u.y() * v.x()) / length;
  return u.dot(v) < 0 && off_line <= tol;
}

// The linear pass: each point, after popping the kept points it makes fold back or duplicates.
Polyline without_folds(const Polyline& line, double tol) {
  Polyline out;
  out.reserve(line.size());
  for (const Eigen::Vector2d& p : line) {
    bool duplicate = !out.empty() && (p - out.back()).norm() <= tol;
    while (!duplicate && out.size() >= 2 && folds_back(out[out.size() - 2], out.back(), p, tol)) {
      out.pop_back();
      duplicate = (p - out.back()).norm() <= tol;
    }
    if (!duplicate) out.push_back(p);
  }
  return out;
}

}  // namespace

Polyline remove_fold_backs(const Polyline& line, double tol) {
  if (!is_closed(line, 0.0)) return without_folds(line, tol);
  Polyline ring = without_folds(Polyline(line.begin(), line.end() - 1), tol);
  // The junction of the cyclic sequence: the last point against the first, the first against the
  // last and the second.
  bool changed = true;
  while (changed && ring.size() >= 3) {
    changed = false;
    const size_t n = ring.size();
    if ((ring[n - 1] - ring[0]).norm() <= tol || folds_back(ring[n - 2], ring[n - 1], ring[0], tol)) {
      ring.pop_back();
      changed = true;
    } else if (folds_back(ring[n - 1], ring[0], ring[1], tol)) {
      ring.erase(ring.begin());
      changed = true;
    }
  }
  if (!ring.empty()) ring.push_back(ring.front());
  return ring;
}

bool is_zero_width_ring(const Polyline& ring, double tol) {
  const Polyline closed = close_ring(ring);
  const double perimeter = polyline_length(closed);
  return perimeter == 0 || 2.0 * std::abs(signed_area(closed)) < tol * perimeter;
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
