#include "flexmap/geometry/map_elements.h"

#include <algorithm>
#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/geometry/geos_ops.h"

namespace flexmap::geometry {
namespace {

// Axis-aligned bounds in the global frame, to skip elements far from the patch cheaply.
struct Bounds {
  Eigen::Vector2d lo, hi;
};

Bounds bounds_of(const Polyline& line) {
  Bounds b{line.front(), line.front()};
  for (const auto& p : line) {
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  }
  return b;
}

bool overlaps(const Bounds& b, const Bounds& window) {
  return b.lo.x() <= window.hi.x() && b.hi.x() >= window.lo.x() && b.lo.y() <= window.hi.y() &&
         b.hi.y() >= window.lo.y();
}

Polyline to_ego(const Polyline& line, const Rigid3& ego_to_global) {
  Polyline out;
  out.reserve(line.size());
  for (const auto& p : line) out.push_back(global_to_ego_2d(p, ego_to_global));
  return out;
}

Polygon to_ego(const Polygon& polygon, const Rigid3& ego_to_global) {
  Polygon out{to_ego(polygon.exterior, ego_to_global), {}};
  for (const auto& h : polygon.holes) out.holes.push_back(to_ego(h, ego_to_global));
  return out;
}

void check_polygon(const Polygon& polygon, const std::string& what) {
  check_polyline(polygon.exterior, what + " exterior", 3);
  for (size_t i = 0; i < polygon.holes.size(); ++i) {
    check_polyline(polygon.holes[i], what + " hole " + std::to_string(i), 3);
  }
}

// Clockwise when `clockwise`, counter-clockwise otherwise.
Polyline oriented(Polyline ring, bool clockwise) {
  const double area = signed_area(ring);
  if ((clockwise && area > 0) || (!clockwise && area < 0)) ring = reversed(ring);
  return ring;
}

}  // namespace

const char* class_name(int cls) {
  switch (cls) {
    case kDivider:
      return "divider";
    case kPedCrossing:
      return "ped_crossing";
    case kBoundary:
      return "boundary";
    default:
      throw input_error("map class", "unknown class id " + std::to_string(cls) + " (expected 0, 1 or 2)");
  }
}

Eigen::Vector2d global_to_ego_2d(const Eigen::Vector2d& p_global, const Rigid3& ego_to_global) {
  const Eigen::Vector2d t = ego_to_global.translation.head<2>();
  return rotation_2d(-ego_to_global.yaw()) * (p_global - t);
}

std::vector<MapElement> build_patch_elements(const MapLayers& layers, const Rigid3& ego_to_global, double patch_size,
                                             const std::string& context) {
  const std::string where = context.empty() ? "map patch" : context;
  if (!std::isfinite(patch_size) || patch_size <= 0) {
    throw input_error(where, "patch_size must be > 0 (got " + std::to_string(patch_size) + ")");
  }
  if (!ego_to_global.rotation.allFinite() || !ego_to_global.translation.allFinite()) {
    throw input_error(where, "ego pose has a non-finite entry");
  }
  const GeosContext& ctx = thread_geos_context();
  const double half = 0.5 * patch_size;
  // Global-frame window that holds the rotated patch (+ the boundary cut margin).
  const double reach = std::sqrt(2.0) * (half + kBoundaryCutMargin);
  const Eigen::Vector2d centre = ego_to_global.translation.head<2>();
  const Bounds window{(centre.array() - reach).matrix(), (centre.array() + reach).matrix()};

  const GeomPtr patch = make_box(ctx, -half, -half, half, half);
  std::vector<MapElement> out;

  // Dividers: lines clipped as lines.
  for (size_t i = 0; i < layers.dividers.size(); ++i) {
    const Polyline& line = layers.dividers[i];
    check_polyline(line, where + ": divider " + std::to_string(i));
    if (!overlaps(bounds_of(line), window)) continue;
    for (Polyline& piece : clip_line(ctx, to_ego(line, ego_to_global), patch.get())) {
      out.push_back(MapElement{kDivider, std::move(piece), false, static_cast<int>(i)});
    }
  }

  // Ped crossings: clipped as areas, then the union of overlapping ones (unless merged already).
  std::vector<Polygon> crossings;
  for (size_t i = 0; i < layers.crossings.size(); ++i) {
    const Polygon& polygon = layers.crossings[i];
    check_polygon(polygon, where + ": crossing " + std::to_string(i));
    if (!overlaps(bounds_of(polygon.exterior), window)) continue;
    for (Polyline& ring : clip_area(ctx, to_ego(polygon, ego_to_global), patch.get())) {
      crossings.push_back(Polygon{std::move(ring), {}});
    }
  }
  const std::vector<Polygon> parts = layers.crossings_merged ? std::move(crossings) : union_polygons(ctx, crossings);
  for (const Polygon& part : parts) {
    out.push_back(MapElement{kPedCrossing, oriented(remove_duplicates(part.exterior), true), true, -1});
  }

  // Boundaries: union of the road surfaces (cut to the patch + margin first, to keep the union
  // local), rings clipped as lines to the patch.
  const GeomPtr cut_box = make_box(ctx, -half - kBoundaryCutMargin, -half - kBoundaryCutMargin,
                                   half + kBoundaryCutMargin, half + kBoundaryCutMargin);
  std::vector<Polygon> surfaces;
  for (size_t i = 0; i < layers.road_surfaces.size(); ++i) {
    const Polygon& polygon = layers.road_surfaces[i];
    check_polygon(polygon, where + ": road surface " + std::to_string(i));
    if (!overlaps(bounds_of(polygon.exterior), window)) continue;
    const GeomPtr g = make_valid(ctx, make_polygon(ctx, to_ego(polygon, ego_to_global)).get());
    const GeomPtr cut = intersection(ctx, g.get(), cut_box.get());
    for (Polygon& part : extract_polygons(ctx, cut.get())) surfaces.push_back(std::move(part));
  }
  for (const Polygon& part : union_polygons(ctx, surfaces)) {
    std::vector<Polyline> rings{oriented(part.exterior, true)};
    for (const Polyline& hole : part.holes) rings.push_back(oriented(hole, false));
    for (const Polyline& ring : rings) {
      for (Polyline& piece : clip_line(ctx, ring, patch.get())) {
        out.push_back(MapElement{kBoundary, std::move(piece), false, -1});
      }
    }
  }
  return out;
}

}  // namespace flexmap::geometry
