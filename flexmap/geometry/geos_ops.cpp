#include "flexmap/geometry/geos_ops.h"

#include <cmath>

#include "flexmap/core/error.h"

namespace flexmap::geometry {
namespace {

GEOSCoordSequence* make_sequence(const GeosContext& ctx, const Polyline& points) {
  // Polyline stores Vector2d contiguously: [K, 2] doubles, x then y.
  static_assert(sizeof(Eigen::Vector2d) == 2 * sizeof(double), "Vector2d must be two packed doubles");
  GEOSCoordSequence* seq = GEOSCoordSeq_copyFromBuffer_r(ctx.handle(), points.data()->data(),
                                                         static_cast<unsigned int>(points.size()), 0, 0);
  if (seq == nullptr) ctx.own(nullptr, "CoordSeq_copyFromBuffer");  // throws
  return seq;
}

GEOSGeometry* make_ring_raw(const GeosContext& ctx, const Polyline& ring, const std::string& what) {
  check_polyline(ring, what, 3);
  Polyline closed = remove_duplicates(close_ring(ring));
  if (closed.size() < 4) throw input_error(what, "ring needs at least 3 distinct vertices");
  GEOSGeometry* g = GEOSGeom_createLinearRing_r(ctx.handle(), make_sequence(ctx, closed));
  if (g == nullptr) ctx.own(nullptr, "createLinearRing");
  return g;
}

void collect(const GeosContext& ctx, const GEOSGeometry* g, std::vector<const GEOSGeometry*>& out, int type) {
  const int id = GEOSGeomTypeId_r(ctx.handle(), g);
  if (id == -1) ctx.own(nullptr, "GeomTypeId");
  if (id == GEOS_MULTIPOINT || id == GEOS_MULTILINESTRING || id == GEOS_MULTIPOLYGON || id == GEOS_GEOMETRYCOLLECTION) {
    const int n = GEOSGetNumGeometries_r(ctx.handle(), g);
    for (int i = 0; i < n; ++i) collect(ctx, GEOSGetGeometryN_r(ctx.handle(), g, i), out, type);
    return;
  }
  const bool is_line = id == GEOS_LINESTRING || id == GEOS_LINEARRING;
  if ((type == GEOS_LINESTRING && is_line) || (type == GEOS_POLYGON && id == GEOS_POLYGON)) {
    if (!ctx.check_predicate(GEOSisEmpty_r(ctx.handle(), g), "isEmpty")) out.push_back(g);
  }
}

}  // namespace

GeomPtr make_line(const GeosContext& ctx, const Polyline& line) {
  check_polyline(line, "GEOS line");
  return ctx.own(GEOSGeom_createLineString_r(ctx.handle(), make_sequence(ctx, line)), "createLineString");
}

GeomPtr make_polygon(const GeosContext& ctx, const Polygon& polygon) {
  GEOSGeometry* shell = make_ring_raw(ctx, polygon.exterior, "GEOS polygon exterior");
  std::vector<GEOSGeometry*> holes;
  try {
    for (size_t i = 0; i < polygon.holes.size(); ++i) {
      holes.push_back(make_ring_raw(ctx, polygon.holes[i], "GEOS polygon hole " + std::to_string(i)));
    }
  } catch (...) {
    GEOSGeom_destroy_r(ctx.handle(), shell);
    for (GEOSGeometry* h : holes) GEOSGeom_destroy_r(ctx.handle(), h);
    throw;
  }
  return ctx.own(GEOSGeom_createPolygon_r(ctx.handle(), shell, holes.empty() ? nullptr : holes.data(),
                                          static_cast<unsigned int>(holes.size())),
                 "createPolygon");
}

GeomPtr make_box(const GeosContext& ctx, double x_min, double y_min, double x_max, double y_max) {
  if (!std::isfinite(x_min) || !std::isfinite(y_min) || !std::isfinite(x_max) || !std::isfinite(y_max) ||
      !(x_min < x_max) || !(y_min < y_max)) {
    throw input_error("GEOS box", "needs finite x_min < x_max and y_min < y_max");
  }
  return ctx.own(GEOSGeom_createRectangle_r(ctx.handle(), x_min, y_min, x_max, y_max), "createRectangle");
}

GeomPtr make_collection(const GeosContext& ctx, std::vector<GeomPtr>& parts) {
  std::vector<GEOSGeometry*> raw;
  raw.reserve(parts.size());
  for (auto& p : parts) raw.push_back(p.release());
  parts.clear();
  return ctx.own(GEOSGeom_createCollection_r(ctx.handle(), GEOS_GEOMETRYCOLLECTION, raw.empty() ? nullptr : raw.data(),
                                             static_cast<unsigned int>(raw.size())),
                 "createCollection");
}

Polyline to_polyline(const GeosContext& ctx, const GEOSGeometry* g) {
  const GEOSCoordSequence* seq = GEOSGeom_getCoordSeq_r(ctx.handle(), g);
  if (seq == nullptr) ctx.own(nullptr, "getCoordSeq");
  unsigned int size = 0;
  ctx.check_status(GEOSCoordSeq_getSize_r(ctx.handle(), seq, &size), "CoordSeq_getSize");
  Polyline out(size);
  if (size > 0)
    ctx.check_status(GEOSCoordSeq_copyToBuffer_r(ctx.handle(), seq, out.data()->data(), 0, 0), "CoordSeq_copyToBuffer");
  return out;
}

std::vector<Polyline> extract_lines(const GeosContext& ctx, const GEOSGeometry* g) {
  std::vector<const GEOSGeometry*> parts;
  collect(ctx, g, parts, GEOS_LINESTRING);
  std::vector<Polyline> out;
  for (const GEOSGeometry* p : parts) out.push_back(to_polyline(ctx, p));
  return out;
}

std::vector<Polygon> extract_polygons(const GeosContext& ctx, const GEOSGeometry* g) {
  std::vector<const GEOSGeometry*> parts;
  collect(ctx, g, parts, GEOS_POLYGON);
  std::vector<Polygon> out;
  for (const GEOSGeometry* p : parts) {
    Polygon poly;
    const GEOSGeometry* shell = GEOSGetExteriorRing_r(ctx.handle(), p);
    if (shell == nullptr) ctx.own(nullptr, "GetExteriorRing");
    poly.exterior = to_polyline(ctx, shell);
    const int n = GEOSGetNumInteriorRings_r(ctx.handle(), p);
    if (n < 0) ctx.own(nullptr, "GetNumInteriorRings");
    for (int i = 0; i < n; ++i) {
      const GEOSGeometry* hole = GEOSGetInteriorRingN_r(ctx.handle(), p, i);
      if (hole == nullptr) ctx.own(nullptr, "GetInteriorRingN");
      poly.holes.push_back(to_polyline(ctx, hole));
    }
    out.push_back(std::move(poly));
  }
  return out;
}

GeomPtr intersection(const GeosContext& ctx, const GEOSGeometry* a, const GEOSGeometry* b) {
  return ctx.own(GEOSIntersection_r(ctx.handle(), a, b), "Intersection");
}

GeomPtr unary_union(const GeosContext& ctx, const GEOSGeometry* g) {
  return ctx.own(GEOSUnaryUnion_r(ctx.handle(), g), "UnaryUnion");
}

GeomPtr buffer_flat(const GeosContext& ctx, const GEOSGeometry* g, double distance) {
  return ctx.own(GEOSBufferWithStyle_r(ctx.handle(), g, distance, 16, GEOSBUF_CAP_FLAT, GEOSBUF_JOIN_MITRE, 5.0),
                 "BufferWithStyle");
}

GeomPtr simplify_preserving(const GeosContext& ctx, const GEOSGeometry* g, double tolerance) {
  return ctx.own(GEOSTopologyPreserveSimplify_r(ctx.handle(), g, tolerance), "TopologyPreserveSimplify");
}

GeomPtr minimum_rotated_rectangle(const GeosContext& ctx, const GEOSGeometry* g) {
  return ctx.own(GEOSMinimumRotatedRectangle_r(ctx.handle(), g), "MinimumRotatedRectangle");
}

double area(const GeosContext& ctx, const GEOSGeometry* g) {
  double a = 0;
  if (!GEOSArea_r(ctx.handle(), g, &a)) throw runtime_error("GEOS", "Area failed");
  return a;
}

bool intersects(const GeosContext& ctx, const GEOSGeometry* a, const GEOSGeometry* b) {
  const char r = GEOSIntersects_r(ctx.handle(), a, b);
  if (r == 2) throw runtime_error("GEOS", "Intersects failed");
  return r == 1;
}

GeomPtr line_merge_directed(const GeosContext& ctx, const GEOSGeometry* g) {
  return ctx.own(GEOSLineMergeDirected_r(ctx.handle(), g), "LineMergeDirected");
}

bool is_valid_polygon(const GeosContext& ctx, const Polygon& polygon) {
  try {
    const GeomPtr g = make_polygon(ctx, polygon);
    return ctx.check_predicate(GEOSisValid_r(ctx.handle(), g.get()), "isValid");
  } catch (const Error&) {
    return false;  // a ring GEOS cannot even build
  }
}

GeomPtr make_valid(const GeosContext& ctx, const GEOSGeometry* g) {
  if (ctx.check_predicate(GEOSisValid_r(ctx.handle(), g), "isValid"))
    return ctx.own(GEOSGeom_clone_r(ctx.handle(), g), "clone");
  return ctx.own(GEOSMakeValid_r(ctx.handle(), g), "MakeValid");
}

std::vector<Polyline> clip_line(const GeosContext& ctx, const Polyline& line, const GEOSGeometry* clip) {
  const GeomPtr g = make_line(ctx, line);
  const GeomPtr cut = intersection(ctx, g.get(), clip);
  // Merge only the linear parts (an intersection can also hold isolated touch points).
  std::vector<GeomPtr> lines;
  for (const Polyline& piece : extract_lines(ctx, cut.get())) lines.push_back(make_line(ctx, piece));
  if (lines.empty()) return {};
  const GeomPtr merged = line_merge_directed(ctx, make_collection(ctx, lines).get());
  std::vector<Polyline> out;
  for (Polyline& piece : extract_lines(ctx, merged.get())) {
    piece = remove_duplicates(piece);
    if (piece.size() >= 2 && polyline_length(piece) > 0) out.push_back(std::move(piece));
  }
  return out;
}

std::vector<Polyline> clip_area(const GeosContext& ctx, const Polygon& polygon, const GEOSGeometry* clip) {
  const GeomPtr g = make_valid(ctx, make_polygon(ctx, polygon).get());
  const GeomPtr cut = intersection(ctx, g.get(), clip);
  const bool clockwise = signed_area(polygon.exterior) < 0;
  std::vector<Polyline> out;
  for (Polygon& part : extract_polygons(ctx, cut.get())) {
    Polyline ring = remove_duplicates(part.exterior);
    const double a = signed_area(ring);
    if (ring.size() < 4 || a == 0) continue;
    out.push_back((a < 0) == clockwise ? std::move(ring) : reversed(ring));
  }
  return out;
}

std::vector<Polygon> union_polygons(const GeosContext& ctx, const std::vector<Polygon>& polygons) {
  if (polygons.empty()) return {};
  std::vector<GeomPtr> parts;
  parts.reserve(polygons.size());
  for (const Polygon& p : polygons) parts.push_back(make_valid(ctx, make_polygon(ctx, p).get()));
  const GeomPtr all = make_collection(ctx, parts);
  const GeomPtr merged = unary_union(ctx, all.get());
  return extract_polygons(ctx, merged.get());
}

}  // namespace flexmap::geometry
