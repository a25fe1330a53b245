#include "flexmap/data/synthetic/road_network.h"

#include <algorithm>
#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/core/random.h"

namespace flexmap::data::synthetic {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kStep = 1.0;  // centre line sampling, m

Eigen::Vector2d left_normal(const Eigen::Vector2d& t) { return {-t.y(), t.x()}; }
Eigen::Vector2d dir(double heading) { return {std::cos(heading), std::sin(heading)}; }

struct Piece {
  double s0 = 0, s1 = 0;
  bool straight = true;
};

struct Window {
  double s0, s1;
};

// [0, length] minus the windows: the pieces of a divider between intersections and crossings.
std::vector<Window> keep_ranges(double length, std::vector<Window> cuts) {
  std::sort(cuts.begin(), cuts.end(), [](const Window& a, const Window& b) { return a.s0 < b.s0; });
  std::vector<Window> out;
  double at = 0;
  for (const auto& c : cuts) {
    if (c.s0 > at) out.push_back({at, c.s0});
    at = std::max(at, c.s1);
  }
  if (at < length) out.push_back({at, length});
  std::vector<Window> kept;
  for (const auto& w : out) {
    if (w.s1 - w.s0 >= 2.0) kept.push_back(w);
  }
  return kept;
}

Road make_straight_road(const Eigen::Vector2d& start, const Eigen::Vector2d& direction, double length) {
  Road road;
  const int n = std::max(1, static_cast<int>(std::ceil(length / kStep)));
  for (int i = 0; i <= n; ++i) {
    const double s = length * i / n;
    road.center.push_back(start + s * direction);
    road.s.push_back(s);
  }
  return road;
}

// Painting style shared by the dividers of one road.
struct DividerStyle {
  bool lanes_dashed = true;
  double dash = 3.0, gap = 6.0, width = 0.15;
  bool center_double = true, center_dashed = false;
};

DividerStyle draw_style(const SyntheticWorldOptions& o, const Road& road, Rng& rng) {
  DividerStyle st;
  st.lanes_dashed = rng.chance(o.dashed_probability());
  st.dash = rng.chance(0.5) ? 3.0 : 2.0;
  st.gap = rng.chance(0.5) ? 6.0 : 4.0;
  st.width = rng.uniform(0.12, 0.2);
  const bool wide = road.lanes_left >= 2 || road.lanes_right >= 2;
  st.center_double = wide ? rng.chance(0.8) : rng.chance(0.3);
  st.center_dashed = !st.center_double && !wide && rng.chance(0.5);
  return st;
}

void add_dividers(RoadNetwork& net, int road_index, const DividerStyle& st, const std::vector<Window>& cuts) {
  const Road& road = net.roads[road_index];
  const auto ranges = keep_ranges(road.length(), cuts);
  auto add = [&](double offset, DividerKind kind) {
    for (const auto& r : ranges) {
      Divider d;
      d.line = road.offset_curve(r.s0, r.s1, offset);
      d.kind = kind;
      d.road = road_index;
      d.width = st.width;
      d.dash = st.dash;
      d.gap = st.gap;
      if (kind == DividerKind::kRoad) {
        d.color = PaintColor::kYellow;
        d.double_line = st.center_double;
        d.dashed = st.center_dashed;
      } else {
        d.color = PaintColor::kWhite;
        d.dashed = st.lanes_dashed;
      }
      net.dividers.push_back(std::move(d));
    }
  };
  add(0.0, DividerKind::kRoad);
  for (int k = 1; k < road.lanes_left; ++k) add(k * road.lane_width, DividerKind::kLane);
  for (int k = 1; k < road.lanes_right; ++k) add(-k * road.lane_width, DividerKind::kLane);
}

Polygon road_polygon(const Road& road) {
  Polygon p;
  p.exterior = road.offset_curve(0, road.length(), road.left_width());
  const auto right = road.offset_curve(0, road.length(), -road.right_width());
  p.exterior.insert(p.exterior.end(), right.rbegin(), right.rend());
  p.exterior.push_back(p.exterior.front());
  return p;
}

// Distance from q to the nearest point of `pts` (brute force; a few thousand points per scene).
double nearest(const Eigen::Vector2d& q, const std::vector<Eigen::Vector2d>& pts) {
  double best = 1e18;
  for (const auto& p : pts) best = std::min(best, (p - q).squaredNorm());
  return std::sqrt(best);
}

void shift_network(RoadNetwork& net, const Eigen::Vector2d& delta) {
  auto shift = [&](Polyline& line) {
    for (auto& p : line) p += delta;
  };
  for (auto& r : net.roads) shift(r.center);
  for (auto& s : net.surfaces) shift(s.polygon.exterior);
  for (auto& d : net.dividers) shift(d.line);
  for (auto& c : net.crossings) c.center += delta;
  net.min_corner += delta;
  net.max_corner += delta;
}

// Draws one piece of the main road (a straight piece, or an arc kept within +-80 deg of heading0)
// and appends its centre line to `main` (advancing `pos` and `heading`) and the piece to `pieces`.
void append_main_piece(const SyntheticWorldOptions& o, Rng& rng, double heading0, double& heading, Eigen::Vector2d& pos,
                       Road& main, std::vector<Piece>& pieces) {
  Piece piece;
  piece.s0 = main.s.back();
  piece.straight = pieces.empty() || !rng.chance(o.curve_probability());
  double radius = 0, turn = 0;
  if (!piece.straight) {
    radius = rng.uniform(o.curve_radius()[0], o.curve_radius()[1]);
    turn = rng.uniform(15.0, 70.0) * kPi / 180.0 * rng.sign();
    if (std::abs(heading + turn - heading0) > 80.0 * kPi / 180.0) turn = -turn;
    if (std::abs(heading + turn - heading0) > 80.0 * kPi / 180.0) turn = heading0 - heading;
    piece.straight = std::abs(turn) < 5.0 * kPi / 180.0;  // too little turn left: a straight piece
  }
  if (piece.straight) {
    const double len = rng.uniform(40.0, 130.0);
    const int n = static_cast<int>(std::ceil(len / kStep));
    for (int i = 1; i <= n; ++i) {
      main.center.push_back(pos + (len * i / n) * dir(heading));
      main.s.push_back(piece.s0 + len * i / n);
    }
    pos = main.center.back();
  } else {
    const double len = std::abs(turn) * radius;
    const Eigen::Vector2d centre = pos + (turn > 0 ? 1.0 : -1.0) * radius * left_normal(dir(heading));
    const int n = std::max(1, static_cast<int>(std::ceil(len / kStep)));
    const double a0 = std::atan2(pos.y() - centre.y(), pos.x() - centre.x());
    for (int i = 1; i <= n; ++i) {
      const double a = a0 + turn * i / n;
      main.center.push_back(centre + radius * dir(a));
      main.s.push_back(piece.s0 + len * i / n);
    }
    heading += turn;
    pos = main.center.back();
  }
  piece.s1 = main.s.back();
  pieces.push_back(piece);
}

// Main road: straight pieces and arcs (listed in `pieces`), heading kept within +-80 deg of the
// start, so the road never turns back onto itself.
Road make_main_road(const SyntheticWorldOptions& o, Rng& rng, double min_length, std::vector<Piece>& pieces) {
  Road main;
  main.lanes_right = static_cast<int>(rng.integer(o.min_lanes(), o.max_lanes()));
  main.lanes_left = rng.chance(0.75) ? main.lanes_right : static_cast<int>(rng.integer(o.min_lanes(), o.max_lanes()));
  main.lane_width = rng.uniform(o.lane_width()[0], o.lane_width()[1]);
  const double heading0 = rng.uniform(-kPi, kPi);
  double heading = heading0;
  Eigen::Vector2d pos = Eigen::Vector2d::Zero();
  main.center.push_back(pos);
  main.s.push_back(0);
  const double length_goal = min_length + 20.0;
  while (main.s.back() < length_goal) append_main_piece(o, rng, heading0, heading, pos, main, pieces);
  return main;
}

// Working state of the pass along the main road's pieces that places intersections (with their
// side roads, surfaces, crossings and dividers) and mid-block crossings.
struct MainRoadFeatures {
  // `m` is the main road (a copy: side roads are appended to net.roads), lm / rm its widths.
  MainRoadFeatures(const SyntheticWorldOptions& o_, Rng& rng_, RoadNetwork& net_, const Road& m_, double lm_,
                   double rm_)
      : o(o_), rng(rng_), net(net_), m(m_), lm(lm_), rm(rm_) {}

  const SyntheticWorldOptions& o;
  Rng& rng;
  RoadNetwork& net;
  const Road& m;
  const double lm, rm;
  std::vector<Window> main_cuts;          // main road divider cuts (intersections, crossings)
  std::vector<Eigen::Vector2d> occupied;  // centre points of other side roads (overlap test)
  double last_intersection = -1e9;

  // One piece: an intersection when drawn (straight pieces of >= 50 m), else maybe a mid-block crossing.
  void add_piece_features(const Piece& piece) {
    const double len = piece.s1 - piece.s0;
    const bool try_intersection = piece.straight && len >= 50.0 && rng.chance(o.intersection_probability());
    if (!try_intersection) {
      add_midblock_crossing(piece, len);
      return;
    }
    add_intersection(piece);
  }

  // A mid-block crossing on a straight piece of >= 30 m, with probability midblock_crossing_probability.
  void add_midblock_crossing(const Piece& piece, double len) {
    if (piece.straight && len >= 30.0 && rng.chance(o.midblock_crossing_probability())) {
      Crossing c;
      const double sc = rng.uniform(piece.s0 + 10.0, piece.s1 - 10.0);
      c.center = m.point(sc);
      c.along = m.tangent(sc);
      c.half_along = rng.uniform(1.5, 2.5);
      c.half_across = (lm + rm) / 2;
      c.offset_across = (lm - rm) / 2;
      c.stripe = rng.uniform(0.4, 0.6);
      c.stripe_gap = rng.uniform(0.5, 0.8);
      net.crossings.push_back(c);
      main_cuts.push_back({sc - c.half_along - 1.0, sc + c.half_along + 1.0});
    }
  }

  // An intersection on the piece (skipped when too close to the last one or when no arm fits):
  // the side road, its surfaces, the crossings on its arms and the dividers' cuts.
  void add_intersection(const Piece& piece) {
    const double si = rng.uniform(piece.s0 + 25.0, piece.s1 - 25.0);
    if (si - last_intersection < 60.0) return;
    const Eigen::Vector2d p = m.point(si), t = m.tangent(si), n = left_normal(t);
    Road cross;
    cross.lanes_right = static_cast<int>(rng.integer(o.min_lanes(), std::min<int64_t>(o.max_lanes(), 3)));
    cross.lanes_left = rng.chance(0.75)
                           ? cross.lanes_right
                           : static_cast<int>(rng.integer(o.min_lanes(), std::min<int64_t>(o.max_lanes(), 3)));
    cross.lane_width = rng.uniform(o.lane_width()[0], o.lane_width()[1]);
    const double lc = cross.left_width(), rc = cross.right_width();  // along -t / +t
    const double radius = rng.uniform(3.0, 8.0);
    const double depth = rng.uniform(3.0, 4.5);
    bool arm_left = true, arm_right = true;
    if (rng.chance(o.t_junction_probability())) (rng.chance(0.5) ? arm_left : arm_right) = false;
    double len_left = arm_left ? rng.uniform(35.0, 70.0) + lm : 0.0;
    double len_right = arm_right ? rng.uniform(35.0, 70.0) + rm : 0.0;
    limit_arms(si, p, n, lc, rc, len_left, len_right);
    if (len_left <= 0 && len_right <= 0) return;
    arm_left = len_left > 0;
    arm_right = len_right > 0;
    last_intersection = si;
    // A T-junction's side road starts at the main road's centre line (covered by the main road).
    const double start = arm_right ? -len_right : 0.0;
    const double end = arm_left ? len_left : 0.0;
    const int side_index = add_side_road(cross, p, n, start, end);
    add_intersection_surfaces(p, t, n, lc, rc, radius, arm_left, arm_right);
    // Crossings on the arms and divider cuts around the intersection.
    const double gap_main_before = lc + radius + 0.5, gap_main_after = rc + radius + 0.5;
    main_cuts.push_back({si - gap_main_before - depth - 1.0, si + gap_main_after + depth + 1.0});
    add_crossing(m.point(si - gap_main_before - depth / 2), t, (lm + rm) / 2, (lm - rm) / 2, 0, depth);
    add_crossing(m.point(si + gap_main_after + depth / 2), t, (lm + rm) / 2, (lm - rm) / 2, 0, depth);
    // Left normal of the side road's direction n is -t: the side road spans [-rc, lc] there.
    if (arm_left)
      add_crossing(p + (lm + radius + 0.5 + depth / 2) * n, n, (lc + rc) / 2, (lc - rc) / 2, side_index, depth);
    if (arm_right)
      add_crossing(p - (rm + radius + 0.5 + depth / 2) * n, n, (lc + rc) / 2, (lc - rc) / 2, side_index, depth);
    const double at_main = -start;  // side road arc length at the main road's centre line
    add_dividers(net, side_index, draw_style(o, net.roads[side_index], rng),
                 {{at_main - rm - radius - depth - 1.5, at_main + lm + radius + depth + 1.5}});
  }

  // Shortens (or drops: length 0) arms that would run into the main road elsewhere or into another side road.
  void limit_arms(double si, const Eigen::Vector2d& p, const Eigen::Vector2d& n, double lc, double rc, double& len_left,
                  double& len_right) const {
    std::vector<Eigen::Vector2d> others = occupied;
    for (size_t k = 0; k < m.center.size(); ++k) {
      if (std::abs(m.s[k] - si) > 45.0) others.push_back(m.center[k]);
    }
    const double clearance = std::max(lm, rm) + std::max(lc, rc) + 6.0;
    auto limit_arm = [&](double sign, double& len, double edge) {
      for (double d = edge + 5.0; d <= len; d += 2.0) {
        if (nearest(p + sign * d * n, others) < clearance) {
          len = d - 15.0;
          break;
        }
      }
      if (len < edge + 20.0) len = 0.0;
    };
    if (len_left > 0) limit_arm(1.0, len_left, lm);
    if (len_right > 0) limit_arm(-1.0, len_right, rm);
  }

  // Adds the side road (along n through p, arc length [start, end] from p) with the lanes of
  // `cross` and its surface; returns its index in net.roads.
  int add_side_road(const Road& cross, const Eigen::Vector2d& p, const Eigen::Vector2d& n, double start, double end) {
    Road side = make_straight_road(p + start * n, n, end - start);
    side.lanes_left = cross.lanes_left;
    side.lanes_right = cross.lanes_right;
    side.lane_width = cross.lane_width;
    const int side_index = static_cast<int>(net.roads.size());
    net.roads.push_back(side);
    for (const auto& q : side.center) occupied.push_back(q);
    net.surfaces.push_back({road_polygon(side), false, side_index});
    return side_index;
  }

  // Intersection box and rounded kerb corners (u along t, v along n, origin p).
  void add_intersection_surfaces(const Eigen::Vector2d& p, const Eigen::Vector2d& t, const Eigen::Vector2d& n,
                                 double lc, double rc, double radius, bool arm_left, bool arm_right) {
    auto local = [&](double u, double v) { return Eigen::Vector2d(p + u * t + v * n); };
    RoadSurface box;
    box.polygon.exterior = {local(-lc, -rm), local(rc, -rm), local(rc, lm), local(-lc, lm), local(-lc, -rm)};
    box.is_intersection = true;
    net.surfaces.push_back(box);
    for (double sv : {1.0, -1.0}) {
      if ((sv > 0 && !arm_left) || (sv < 0 && !arm_right)) continue;
      for (double su : {1.0, -1.0}) {
        const double cu = su > 0 ? rc : -lc, cv = sv > 0 ? lm : -rm;
        RoadSurface fillet;
        fillet.is_intersection = true;
        auto& ring = fillet.polygon.exterior;
        ring.push_back(local(cu, cv));
        const double ou = cu + su * radius, ov = cv + sv * radius;  // arc centre
        for (int k = 0; k <= 8; ++k) {
          const double phi = 0.5 * kPi * k / 8;
          ring.push_back(local(ou - su * radius * std::sin(phi), ov - sv * radius * std::cos(phi)));
        }
        ring.push_back(ring.front());
        net.surfaces.push_back(fillet);
      }
    }
  }

  // A zebra crossing of depth `depth` at `centre` across a road, with probability crossing_probability.
  void add_crossing(const Eigen::Vector2d& centre, const Eigen::Vector2d& along, double half_across,
                    double offset_across, int road, double depth) {
    if (!rng.chance(o.crossing_probability())) return;
    Crossing c;
    c.center = centre;
    c.along = along;
    c.half_along = depth / 2;
    c.half_across = half_across;
    c.offset_across = offset_across;
    c.stripe = rng.uniform(0.4, 0.6);
    c.stripe_gap = rng.uniform(0.5, 0.8);
    c.road = road;
    net.crossings.push_back(c);
  }
};

// Bounding box of the road surfaces, then shift to positive coordinates (the box starts at (100, 100)).
void shift_to_positive(RoadNetwork& net) {
  Eigen::Vector2d lo(1e18, 1e18), hi(-1e18, -1e18);
  for (const auto& s : net.surfaces) {
    for (const auto& q : s.polygon.exterior) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  net.min_corner = lo;
  net.max_corner = hi;
  shift_network(net, Eigen::Vector2d(100.0, 100.0) - lo);
}

}  // namespace

Polyline Crossing::ring() const {
  const Eigen::Vector2d a = along, n = left_normal(along);
  const Eigen::Vector2d c = center + offset_across * n;
  Polyline r = {c - half_along * a - half_across * n, c + half_along * a - half_across * n,
                c + half_along * a + half_across * n, c - half_along * a + half_across * n};
  r.push_back(r.front());
  return r;
}

Eigen::Vector2d Road::tangent(double at) const {
  const auto it = std::upper_bound(s.begin(), s.end(), at);
  size_t i =
      static_cast<size_t>(std::clamp<long>(static_cast<long>(it - s.begin()) - 1, 0, static_cast<long>(s.size()) - 2));
  return (center[i + 1] - center[i]).normalized();
}

Eigen::Vector2d Road::point(double at, double offset) const {
  at = std::clamp(at, 0.0, length());
  const auto it = std::upper_bound(s.begin(), s.end(), at);
  size_t i =
      static_cast<size_t>(std::clamp<long>(static_cast<long>(it - s.begin()) - 1, 0, static_cast<long>(s.size()) - 2));
  const double f = (at - s[i]) / std::max(1e-12, s[i + 1] - s[i]);
  const Eigen::Vector2d p = center[i] + f * (center[i + 1] - center[i]);
  // Vertex normals blended, so offset curves of arcs stay smooth.
  auto normal_at = [&](size_t k) {
    const Eigen::Vector2d t = k == 0                   ? (center[1] - center[0])
                              : k + 1 == center.size() ? (center[k] - center[k - 1])
                                                       : (center[k + 1] - center[k - 1]);
    return left_normal(t.normalized());
  };
  const Eigen::Vector2d n = ((1 - f) * normal_at(i) + f * normal_at(i + 1)).normalized();
  return p + offset * n;
}

Polyline Road::offset_curve(double s0, double s1, double offset) const {
  Polyline out;
  out.push_back(point(s0, offset));
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] > s0 + 1e-6 && s[i] < s1 - 1e-6) out.push_back(point(s[i], offset));
  }
  out.push_back(point(s1, offset));
  return out;
}

RoadNetwork generate_road_network(const SyntheticWorldOptions& o, uint64_t seed, double min_length) {
  if (!(min_length > 0)) throw input_error("synthetic world", "min_length must be > 0");
  Rng rng(seed);
  RoadNetwork net;

  std::vector<Piece> pieces;
  net.roads.push_back(make_main_road(o, rng, min_length, pieces));
  const Road m = net.roads[0];  // a copy: side roads are appended to net.roads below
  const double lm = m.left_width(), rm = m.right_width();
  net.surfaces.push_back({road_polygon(m), false, 0});

  MainRoadFeatures features(o, rng, net, m, lm, rm);
  for (const auto& piece : pieces) features.add_piece_features(piece);
  add_dividers(net, 0, draw_style(o, net.roads[0], rng), features.main_cuts);

  shift_to_positive(net);
  return net;
}

geometry::MapLayers to_map_layers(const RoadNetwork& network) {
  geometry::MapLayers layers;
  for (const auto& d : network.dividers) layers.dividers.push_back(d.line);
  for (const auto& c : network.crossings) layers.crossings.push_back({c.ring(), {}});
  for (const auto& s : network.surfaces) layers.road_surfaces.push_back(s.polygon);
  return layers;
}

}  // namespace flexmap::data::synthetic
