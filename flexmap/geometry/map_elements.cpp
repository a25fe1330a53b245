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

// The patch in the global frame: the square of side 2 * half around the ego, rotated by its yaw
// (MapTR's get_patch_coord).
GeomPtr global_patch(const GeosContext& ctx, const Rigid3& ego_to_global, double half) {
  const Eigen::Matrix2d r = rotation_2d(ego_to_global.yaw());
  const Eigen::Vector2d c = ego_to_global.translation.head<2>();
  Polyline ring;
  for (const Eigen::Vector2d& corner : {Eigen::Vector2d(-half, -half), Eigen::Vector2d(half, -half),
                                        Eigen::Vector2d(half, half), Eigen::Vector2d(-half, half)}) {
    ring.push_back(c + r * corner);
  }
  return make_polygon(ctx, Polygon{ring, {}});
}

// A ring without its zero-width artefacts (polyline.h), oriented; empty when all of it is one.
Polyline clean_ring(const Polyline& ring, bool clockwise) {
  const Polyline clean = remove_fold_backs(ring);
  if (clean.size() < 4 || is_zero_width_ring(clean)) return {};
  return oriented(clean, clockwise);
}

// Polygons without zero-width artefacts: each ring without its fold-backs, sliver holes dropped,
// sliver parts dropped (their holes are slivers too). Exteriors clockwise, holes counter-clockwise.
std::vector<Polygon> clean_parts(const std::vector<Polygon>& parts) {
  std::vector<Polygon> out;
  for (const Polygon& part : parts) {
    Polygon p{clean_ring(part.exterior, true), {}};
    if (p.exterior.empty()) continue;
    for (const Polyline& hole : part.holes) {
      Polyline h = clean_ring(hole, false);
      if (!h.empty()) p.holes.push_back(std::move(h));
    }
    out.push_back(std::move(p));
  }
  return out;
}

// The parts of `polygon` (global frame) inside `patch` (global frame), moved to the ego frame,
// holes kept, zero-width artefacts of the cut removed. An invalid polygon is repaired first
// (geos_ops.h make_valid).
std::vector<Polygon> cut_to_patch(const GeosContext& ctx, const Polygon& polygon, const GEOSGeometry* patch,
                                  const Rigid3& ego_to_global) {
  const GeomPtr g = make_valid(ctx, make_polygon(ctx, polygon).get());
  const GeomPtr cut = intersection(ctx, g.get(), patch);
  std::vector<Polygon> out;
  for (const Polygon& part : extract_polygons(ctx, cut.get())) out.push_back(to_ego(part, ego_to_global));
  return clean_parts(out);
}

// Every part's exterior, then every part's holes (MapTR's order).
std::vector<Polyline> rings_of(std::vector<Polygon> parts) {
  std::vector<Polyline> out;
  for (Polygon& part : parts) out.push_back(std::move(part.exterior));
  for (Polygon& part : parts) {
    for (Polyline& hole : part.holes) out.push_back(std::move(hole));
  }
  return out;
}

// The union of clean polygons, cleaned.
std::vector<Polygon> clean_union(const GeosContext& ctx, const std::vector<Polygon>& polygons) {
  return clean_parts(union_polygons(ctx, polygons));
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
  // Global-frame window that holds the rotated patch: elements whose bounds miss it are skipped.
  const double reach = std::sqrt(2.0) * half + 1.0;
  const Eigen::Vector2d centre = ego_to_global.translation.head<2>();
  const Bounds window{(centre.array() - reach).matrix(), (centre.array() + reach).matrix()};
  const GeomPtr patch = global_patch(ctx, ego_to_global, half);
  std::vector<MapElement> out;

  // Dividers: lines cut as lines.
  for (size_t i = 0; i < layers.dividers.size(); ++i) {
    const Polyline& line = layers.dividers[i];
    check_polyline(line, where + ": divider " + std::to_string(i));
    if (!overlaps(bounds_of(line), window)) continue;
    for (const Polyline& piece : clip_line(ctx, line, patch.get())) {
      out.push_back(MapElement{kDivider, to_ego(piece, ego_to_global), false, static_cast<int>(i)});
    }
  }

  // The polygons of a layer cut to the patch, ego frame.
  auto cut_layer = [&](const std::vector<Polygon>& polygons, const std::string& what) {
    std::vector<Polygon> parts;
    for (size_t i = 0; i < polygons.size(); ++i) {
      check_polygon(polygons[i], where + ": " + what + " " + std::to_string(i));
      if (!overlaps(bounds_of(polygons[i].exterior), window)) continue;
      for (Polygon& part : cut_to_patch(ctx, polygons[i], patch.get(), ego_to_global)) parts.push_back(std::move(part));
    }
    return parts;
  };

  // Ped crossings: the union of the cut crossings (unless merged already); every ring is a crossing.
  std::vector<Polygon> crossings = cut_layer(layers.crossings, "crossing");
  if (!layers.crossings_merged) crossings = clean_union(ctx, crossings);
  for (Polyline& ring : rings_of(crossings)) out.push_back(MapElement{kPedCrossing, std::move(ring), true, -1});

  // Boundaries: union of the road surfaces, of the lanes, of both; rings cut as lines to the inset patch.
  std::vector<Polygon> surfaces = clean_union(ctx, cut_layer(layers.road_surfaces, "road surface"));
  for (Polygon& lane : clean_union(ctx, cut_layer(layers.lanes, "lane"))) surfaces.push_back(std::move(lane));
  const double inner = half - kBoundaryInset;
  const GeomPtr inset = make_box(ctx, -inner, -inner, inner, inner);
  for (const Polyline& ring : rings_of(clean_union(ctx, surfaces))) {
    for (Polyline& piece : clip_line(ctx, ring, inset.get())) {
      out.push_back(MapElement{kBoundary, std::move(piece), false, -1});
    }
  }
  return out;
}

}  // namespace flexmap::geometry
