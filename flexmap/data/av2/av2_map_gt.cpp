#include "flexmap/data/av2/av2_map_gt.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <unordered_set>

#include "flexmap/core/error.h"
#include "flexmap/geometry/geos_ops.h"

namespace flexmap::data::av2 {
namespace {

using geometry::GeomPtr;
using geometry::GeosContext;
using geometry::Polygon;
using geometry::Polyline;

constexpr double kSimplifyTolerance = 0.2;  // m, divider paths
constexpr double kDedupBuffer = 1.0;        // m, divider buffers
constexpr double kDedupIou = 0.9;
constexpr double kParallel = 0.01;  // 1 - |cos| below this: parallel crossings

struct Frame {
  Eigen::Matrix3d city_to_ego_r;
  Eigen::Vector3d city_to_ego_t;
  Eigen::Vector2d to_ego(const Eigen::Vector3d& p) const { return (city_to_ego_r * p + city_to_ego_t).head<2>(); }
  Polyline to_ego(const Points3& pts) const {
    Polyline out;
    out.reserve(pts.size());
    for (const auto& p : pts) out.push_back(to_ego(p));
    return out;
  }
};

struct Box2 {
  Eigen::Vector2d lo, hi;
  bool meets(const Box2& o) const {
    return lo.x() <= o.hi.x() && o.lo.x() <= hi.x() && lo.y() <= o.hi.y() && o.lo.y() <= hi.y();
  }
};

Box2 box_of(const Polyline& pts, double pad = 0) {
  Box2 b{pts[0], pts[0]};
  for (const auto& p : pts) {
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  }
  b.lo.array() -= pad;
  b.hi.array() += pad;
  return b;
}

// ---- dividers -------------------------------------------------------------------------------

// One side's boundaries chained into paths (city frame, 3-D; vertices rounded to 1 mm).
class BoundaryGraph {
 public:
  int node(const Eigen::Vector3d& p) {
    const std::array<int64_t, 3> key{std::llround(p.x() * 1000), std::llround(p.y() * 1000),
                                     std::llround(p.z() * 1000)};
    const auto [it, added] = index_.emplace(key, static_cast<int>(points_.size()));
    if (added) {
      points_.emplace_back(key[0] / 1000.0, key[1] / 1000.0, key[2] / 1000.0);
      out_.emplace_back();
      in_degree_.push_back(0);
    }
    return it->second;
  }
  void edge(int a, int b) {
    if (a == b || std::find(out_[a].begin(), out_[a].end(), b) != out_[a].end()) return;
    out_[a].push_back(b);
    ++in_degree_[static_cast<size_t>(b)];
  }
  // Every simple path from a node without incoming edges to one without outgoing edges, sources
  // in node order, each source's paths in depth-first order (as networkx's all_simple_paths).
  // `budget` bounds the paths and `steps` the search (a hostile graph could need exponential time).
  std::vector<Points3> paths(const std::string& map_file, int64_t& budget, int64_t& steps) const {
    std::vector<Points3> out;
    for (size_t s = 0; s < points_.size(); ++s) {
      if (in_degree_[s] != 0) continue;
      std::vector<int> path{static_cast<int>(s)};
      std::vector<size_t> next{0};
      std::vector<char> on_path(points_.size(), 0);
      on_path[s] = 1;
      while (!path.empty()) {
        if (--steps < 0) {
          throw input_error(map_file, "the divider graph needs more than " + std::to_string(kMaxDividerSteps) +
                                          " search steps around one sample");
        }
        const auto n = static_cast<size_t>(path.back());
        if (out_[n].empty() && path.size() > 1 && next.back() == 0) {
          if (--budget < 0) {
            throw input_error(map_file, "the divider graph has more than " + std::to_string(kMaxDividerPaths) +
                                            " paths around one sample");
          }
          Points3 pts;
          for (int m : path) pts.push_back(points_[static_cast<size_t>(m)]);
          out.push_back(std::move(pts));
        }
        size_t& k = next.back();
        if (k < out_[n].size()) {
          const int m = out_[n][k++];
          if (!on_path[static_cast<size_t>(m)]) {
            on_path[static_cast<size_t>(m)] = 1;
            path.push_back(m);
            next.push_back(0);
          }
        } else {
          on_path[n] = 0;
          path.pop_back();
          next.pop_back();
        }
      }
    }
    return out;
  }

 private:
  std::map<std::array<int64_t, 3>, int> index_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<std::vector<int>> out_;
  std::vector<int> in_degree_;
};

std::vector<Polyline> dividers(const GeosContext& ctx, const Av2Map& map, const std::vector<const LaneSegment*>& nearby,
                               const Frame& frame, const GEOSGeometry* patch, int64_t& num_paths) {
  // The sides that have a neighbour, in file order; then shared boundaries kept once.
  std::vector<const LaneSegment*> lefts, rights;
  std::unordered_set<int64_t> left_set, right_set;
  for (const LaneSegment* l : nearby) {
    if (l->is_intersection) continue;
    if (l->left_neighbor) {
      lefts.push_back(l);
      left_set.insert(l->id);
    }
    if (l->right_neighbor) {
      rights.push_back(l);
      right_set.insert(l->id);
    }
  }
  for (const LaneSegment* l : lefts) right_set.erase(*l->left_neighbor);
  for (const LaneSegment* l : rights) {
    if (right_set.count(l->id)) left_set.erase(*l->right_neighbor);
  }
  std::vector<Polyline> lines;
  int64_t budget = kMaxDividerPaths, steps = kMaxDividerSteps;
  for (const bool left : {true, false}) {
    const auto& side = left ? lefts : rights;
    const auto& keep = left ? left_set : right_set;
    BoundaryGraph graph;
    auto boundary = [&](const LaneSegment& l) -> const Points3& { return left ? l.left : l.right; };
    // Lane by lane (the node order decides the order of the sources): its boundary, then the
    // links to its predecessors and successors on the same side.
    for (const LaneSegment* l : side) {
      if (!keep.count(l->id)) continue;
      const Points3& b = boundary(*l);
      for (size_t i = 1; i < b.size(); ++i) graph.edge(graph.node(b[i - 1]), graph.node(b[i]));
      for (int64_t p : l->predecessors) {
        const LaneSegment* pl = map.lane(p);
        if (pl && keep.count(p)) graph.edge(graph.node(boundary(*pl).back()), graph.node(b.front()));
      }
      for (int64_t s : l->successors) {
        const LaneSegment* sl = map.lane(s);
        if (sl && keep.count(s)) graph.edge(graph.node(b.back()), graph.node(boundary(*sl).front()));
      }
    }
    for (const Points3& path : graph.paths(map.file, budget, steps)) {
      ++num_paths;
      const Polyline ego = geometry::remove_duplicates(frame.to_ego(path));
      if (ego.size() < 2) continue;  // vertical: its points differ in height only
      const GeomPtr line = geometry::make_line(ctx, ego);
      const GeomPtr simple = geometry::simplify_preserving(ctx, line.get(), kSimplifyTolerance);
      for (Polyline& piece : geometry::clip_line(ctx, geometry::to_polyline(ctx, simple.get()), patch)) {
        lines.push_back(std::move(piece));
      }
    }
  }
  // De-duplication by the IoU of 1 m buffers, first kept.
  std::vector<GeomPtr> buffers;
  std::vector<Box2> boxes;
  for (const Polyline& l : lines) {
    buffers.push_back(geometry::buffer_flat(ctx, geometry::make_line(ctx, l).get(), kDedupBuffer));
    boxes.push_back(box_of(l, 1.5 * kDedupBuffer));
  }
  std::vector<char> alive(lines.size(), 1);
  std::vector<Polyline> out;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (!alive[i]) continue;
    out.push_back(lines[i]);
    const double ai = geometry::area(ctx, buffers[i].get());
    for (size_t j = i + 1; j < lines.size(); ++j) {
      if (!alive[j] || !boxes[i].meets(boxes[j])) continue;
      const double inter = geometry::area(ctx, geometry::intersection(ctx, buffers[i].get(), buffers[j].get()).get());
      const double uni = ai + geometry::area(ctx, buffers[j].get()) - inter;
      if (uni > 0 && inter / uni >= kDedupIou) alive[j] = 0;
    }
  }
  return out;
}

// ---- crossings ------------------------------------------------------------------------------

// Unit direction of the long side of the minimum rotated rectangle (zero for a degenerate one).
Eigen::Vector2d direction(const GeosContext& ctx, const GEOSGeometry* g) {
  const GeomPtr rect = geometry::minimum_rotated_rectangle(ctx, g);
  const auto rings = geometry::extract_polygons(ctx, rect.get());
  if (rings.empty() || rings[0].exterior.size() < 3) return Eigen::Vector2d::Zero();
  const Polyline& r = rings[0].exterior;
  const Eigen::Vector2d a = r[1] - r[0], b = r[2] - r[1];
  const Eigen::Vector2d d = a.norm() >= b.norm() ? a : b;
  return d.norm() > 0 ? Eigen::Vector2d(d / d.norm()) : Eigen::Vector2d::Zero();
}

std::vector<Polygon> crossings(const GeosContext& ctx, const Av2Map& map, const Frame& frame, const Box2& reach,
                               const GEOSGeometry* patch, int64_t& invalid) {
  struct Item {
    GeomPtr geom;
    Box2 box;
    Eigen::Vector2d dir;
  };
  std::vector<Item> items;
  for (const PedCrossing& c : map.crossings) {
    const Polyline ring = geometry::close_ring({frame.to_ego(c.edge1.front()), frame.to_ego(c.edge1.back()),
                                                frame.to_ego(c.edge2.back()), frame.to_ego(c.edge2.front())});
    if (!reach.meets(box_of(ring))) continue;
    if (!geometry::is_valid_polygon(ctx, Polygon{ring, {}})) {
      ++invalid;
      continue;
    }
    GeomPtr cut = geometry::intersection(ctx, geometry::make_polygon(ctx, Polygon{ring, {}}).get(), patch);
    const auto parts = geometry::extract_polygons(ctx, cut.get());
    if (parts.empty()) continue;
    Box2 box = box_of(parts[0].exterior);  // of the cut crossing, as MapTRv2's index of the cut geometries
    for (const auto& part : parts) {
      const Box2 b = box_of(part.exterior);
      box.lo = box.lo.cwiseMin(b.lo);
      box.hi = box.hi.cwiseMax(b.hi);
    }
    const Eigen::Vector2d dir = direction(ctx, cut.get());
    items.push_back(Item{std::move(cut), box, dir});
  }
  std::vector<char> alive(items.size(), 1);
  std::vector<Polygon> out;
  for (size_t i = 0; i < items.size(); ++i) {
    if (!alive[i]) continue;
    GeomPtr merged = geometry::unary_union(ctx, items[i].geom.get());
    for (size_t j = i + 1; j < items.size(); ++j) {
      if (!alive[j] || !items[i].box.meets(items[j].box)) continue;
      if (1.0 - std::abs(items[i].dir.dot(items[j].dir)) < kParallel) {
        std::vector<GeomPtr> parts;
        parts.push_back(std::move(merged));
        parts.push_back(geometry::unary_union(ctx, items[j].geom.get()));
        const GeomPtr both = geometry::make_collection(ctx, parts);
        merged = geometry::unary_union(ctx, both.get());
        alive[j] = 0;
      }
    }
    for (Polygon& p : geometry::extract_polygons(ctx, merged.get())) out.push_back(Polygon{std::move(p.exterior), {}});
  }
  return out;
}

}  // namespace

namespace {

Av2Layers extract(const Av2Map& map, const geometry::Rigid3& ego_to_city, double patch_size) {
  const GeosContext& ctx = geometry::thread_geos_context();
  const geometry::Rigid3 city_to_ego = ego_to_city.inverse();
  const Frame frame{city_to_ego.rotation, city_to_ego.translation};
  const double half = 0.5 * patch_size;
  const GeomPtr patch = geometry::make_box(ctx, -half, -half, half, half);
  // Elements whose ego-frame bounding box misses this square cannot reach the patch.
  const Box2 reach{Eigen::Vector2d(-half - 2, -half - 2), Eigen::Vector2d(half + 2, half + 2)};
  Av2Layers out;
  out.layers.crossings_merged = true;

  std::vector<const LaneSegment*> nearby;
  for (const LaneSegment& l : map.lanes) {
    Polyline ring = frame.to_ego(l.right);
    const Polyline left = frame.to_ego(l.left);
    ring.insert(ring.end(), left.rbegin(), left.rend());
    ring.push_back(ring.front());
    if (!reach.meets(box_of(ring))) continue;
    const Polygon polygon{ring, {}};
    if (!geometry::is_valid_polygon(ctx, polygon)) {
      ++out.invalid_lanes;
      continue;
    }
    if (geometry::intersects(ctx, geometry::make_polygon(ctx, polygon).get(), patch.get())) nearby.push_back(&l);
  }
  out.layers.dividers = dividers(ctx, map, nearby, frame, patch.get(), out.divider_paths);
  out.layers.crossings = crossings(ctx, map, frame, reach, patch.get(), out.invalid_crossings);
  for (const DrivableArea& a : map.areas) {
    Polyline ring = geometry::close_ring(geometry::remove_duplicates(frame.to_ego(a.boundary)));
    if (!reach.meets(box_of(ring))) continue;
    if (!geometry::is_valid_polygon(ctx, Polygon{ring, {}})) {
      ++out.invalid_areas;
      continue;
    }
    out.layers.road_surfaces.push_back(Polygon{std::move(ring), {}});
  }
  return out;
}

}  // namespace

Av2Layers extract_av2_layers(const Av2Map& map, const geometry::Rigid3& ego_to_city, double patch_size,
                             const std::string& context) {
  try {
    return extract(map, ego_to_city, patch_size);
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.rfind(map.file, 0) == 0) throw;  // names the map already
    throw e.with_context((context.empty() ? "" : context + ": ") + map.file);
  }
}

std::vector<geometry::MapElement> av2_patch_elements(const Av2Map& map, const geometry::Rigid3& ego_to_city,
                                                     double patch_size, const std::string& context) {
  const Av2Layers layers = extract_av2_layers(map, ego_to_city, patch_size, context);
  return geometry::build_patch_elements(layers.layers, geometry::Rigid3::identity(), patch_size, context);
}

}  // namespace flexmap::data::av2
