#pragma once
// Conversions between Polyline / Polygon and GEOS geometries, and the few GEOS operations the
// ground-truth pipeline uses: intersection (clipping), unary union, directed line merge, make-valid.
// All coordinates are 2D, metres, in the caller's frame.
#include <vector>

#include "flexmap/geometry/geos_context.h"
#include "flexmap/geometry/polyline.h"

namespace flexmap::geometry {

// LineString from >= 2 finite points (throws flexmap::Error kInput otherwise).
GeomPtr make_line(const GeosContext& ctx, const Polyline& line);
// Polygon (rings are closed if needed; each needs >= 3 distinct vertices and finite points).
GeomPtr make_polygon(const GeosContext& ctx, const Polygon& polygon);
// Axis-aligned rectangle [x_min, x_max] x [y_min, y_max] (needs x_min < x_max, y_min < y_max).
GeomPtr make_box(const GeosContext& ctx, double x_min, double y_min, double x_max, double y_max);
// A GeometryCollection that owns `parts` (emptied).
GeomPtr make_collection(const GeosContext& ctx, std::vector<GeomPtr>& parts);

// The coordinates of a LineString or LinearRing (2D).
Polyline to_polyline(const GeosContext& ctx, const GEOSGeometry* g);
// Every LineString / LinearRing inside `g` (recursing into collections); points and polygons skipped.
std::vector<Polyline> extract_lines(const GeosContext& ctx, const GEOSGeometry* g);
// Every Polygon inside `g` (recursing into collections), with its holes; empty ones skipped.
std::vector<Polygon> extract_polygons(const GeosContext& ctx, const GEOSGeometry* g);

GeomPtr intersection(const GeosContext& ctx, const GEOSGeometry* a, const GEOSGeometry* b);
GeomPtr unary_union(const GeosContext& ctx, const GEOSGeometry* g);
// Joins lines that meet end-to-start at nodes of degree 2, keeping each line's direction.
GeomPtr line_merge_directed(const GeosContext& ctx, const GEOSGeometry* g);
// True when the polygon (closed rings, >= 4 points each) is valid in the OGC sense, as shapely's
// `is_valid`: no self-intersection, holes inside the shell and not crossing it. Degenerate rings
// (fewer than 4 points, non-finite coordinates) are not valid.
bool is_valid_polygon(const GeosContext& ctx, const Polygon& polygon);
// `g` itself (a clone) when valid, else GEOSMakeValid's repair.
GeomPtr make_valid(const GeosContext& ctx, const GEOSGeometry* g);

// A line clipped as a line to the area `clip`: the pieces inside, in the line's direction. Pieces
// that GEOS splits at a degree-2 node (a closed ring's start vertex) are joined again; a line that
// crosses itself is split at the crossing, as shapely's intersection does. Consecutive duplicate
// points are removed; zero-length pieces dropped.
std::vector<Polyline> clip_line(const GeosContext& ctx, const Polyline& line, const GEOSGeometry* clip);

// A polygon clipped as an area to `clip`: the exterior rings (closed) of the polygonal parts of the
// intersection, each oriented as the input's exterior (a crossing ring keeps its orientation; the
// area a ring encloses meets a convex clip region in parts without holes). An invalid input ring
// (self-intersecting) is repaired with make_valid first. Degenerate (zero-area) parts dropped.
std::vector<Polyline> clip_area(const GeosContext& ctx, const Polygon& polygon, const GEOSGeometry* clip);

// Buffer of a line by `distance` with flat ends and mitred joins (shapely's cap_style=FLAT,
// join_style=MITRE), as MapTRv2 buffers dividers before comparing them.
GeomPtr buffer_flat(const GeosContext& ctx, const GEOSGeometry* g, double distance);
// Douglas-Peucker simplification that keeps the topology (shapely's simplify(preserve_topology=True)).
GeomPtr simplify_preserving(const GeosContext& ctx, const GEOSGeometry* g, double tolerance);
// The minimum-area rotated rectangle around g.
GeomPtr minimum_rotated_rectangle(const GeosContext& ctx, const GEOSGeometry* g);
double area(const GeosContext& ctx, const GEOSGeometry* g);
bool intersects(const GeosContext& ctx, const GEOSGeometry* a, const GEOSGeometry* b);

// Union of polygons (each repaired if invalid) as a list of disjoint polygons with holes.
std::vector<Polygon> union_polygons(const GeosContext& ctx, const std::vector<Polygon>& polygons);

}  // namespace flexmap::geometry
