#pragma once
// 2D polylines on the ground plane (metres, in whichever frame the caller says) and their
// resampling by arc length.
//
// A closed ring is stored as GEOS and shapely store it: the first vertex repeated as the last one,
// so a ring with k distinct vertices has k + 1 points. Resampling a ring to P points walks the whole
// loop, closing segment included, and returns P points with the first repeated last (P - 1
// distinct), as MapTR's `line.interpolate(linspace(0, length, P))` does for polygon exteriors.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace flexmap::geometry {

using Polyline = std::vector<Eigen::Vector2d>;  // [K] points (x, y), m

// A polygon with holes; rings closed or not (closed where needed), any orientation.
struct Polygon {
  Polyline exterior;
  std::vector<Polyline> holes;
};

// Throws flexmap::Error (kInput, prefixed with `context`) when `line` has fewer than `min_points`
// points or a non-finite coordinate.
void check_polyline(const Polyline& line, const std::string& context, size_t min_points = 2);

// Sum of segment lengths, m.
double polyline_length(const Polyline& line);

// True when the first and last points coincide within `tol` (m) and there are at least 4 points
// (a ring needs 3 distinct vertices).
bool is_closed(const Polyline& line, double tol = 1e-9);

// Drops consecutive points closer than `tol` (m) to the previous kept point; the last point is
// kept exactly (so a closed ring stays closed).
Polyline remove_duplicates(const Polyline& line, double tol = 1e-9);

// The ring with the closing point appended when the first and last points differ.
Polyline close_ring(const Polyline& ring);

// Shoelace area of a ring (closed or not), m^2: > 0 counter-clockwise, < 0 clockwise (in a
// right-handed x/y frame: ego, view, global).
double signed_area(const Polyline& ring);

// Zero-width artefacts, as unions of polygons that meet along a seam leave them (gaps and overlaps
// of ~1e-12 m; docs/gt_pipeline.md, "Zero-width artefacts"). kZeroWidth is the tolerance: 1 mm, far
// below any map's precision (nuScenes and AV2 maps are drawn to centimetres) and far above the
// seams' widths, so no drawn feature is touched.
constexpr double kZeroWidth = 1e-3;  // m

// `line` without its fold-backs: a vertex where the line turns back along itself (the next point
// lies within `tol` of the line through the vertex and the point before it, and the direction
// reverses) is removed, and so is a point within `tol` of the point kept before it, repeatedly,
// so an excursion out and back along one path vanishes. A closed ring (first point repeated last)
// is treated cyclically and stays closed (its start vertex may move); an open line keeps its first
// point. The result may have fewer than 2 (line) or 4 (ring) points when all of it was a fold.
Polyline remove_fold_backs(const Polyline& line, double tol = kZeroWidth);

// True when a ring (closed or not) is narrower than `tol` on average, 2 |area| / perimeter < tol:
// a sliver gap or overlap between neighbouring polygons, not a drawn area.
bool is_zero_width_ring(const Polyline& ring, double tol = kZeroWidth);

// The points in reverse order.
Polyline reversed(const Polyline& line);

// `num_points` points at equal arc-length spacing from the first to the last point, both included
// ([num_points] points). Needs num_points >= 2 and a line of positive length; throws otherwise.
Polyline resample_by_length(const Polyline& line, int64_t num_points, const std::string& context = "");

// A ring (closed or not; it is closed first) resampled over its full loop: [num_points] points, the
// first repeated last, so num_points - 1 distinct points starting at the ring's first vertex.
Polyline resample_ring(const Polyline& ring, int64_t num_points, const std::string& context = "");

// Applies a 2D linear map (rotation) to every point: p' = m * p.
Polyline transform_points(const Polyline& line, const Eigen::Matrix2d& m);

}  // namespace flexmap::geometry
