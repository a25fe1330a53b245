// The map expansion (v1.3) JSON of the nuScenes writer (nuscenes_writer.h, map_expansion_json).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "flexmap/data/synthetic/nuscenes_writer.h"

namespace flexmap::data::synthetic {
namespace {

using nlohmann::json;

// Node / line / polygon records of one map, with tokens derived from the location.
class MapBuilder {
 public:
  explicit MapBuilder(std::string location) : location_(std::move(location)) {}

  // Map records carry UUIDs (8-4-4-4-12 hex digits), as in the real map expansion files.
  std::string token(const std::string& kind) {
    std::string t = nuscenes_token(location_ + "/" + kind + "/" + std::to_string(counter_++));
    for (size_t at : {20, 16, 12, 8}) t.insert(at, "-");
    return t;
  }
  std::vector<std::string> nodes(const Polyline& points) {
    std::vector<std::string> tokens;
    for (const auto& p : points) {
      const std::string t = token("node");
      node_.push_back({{"token", t}, {"x", p.x()}, {"y", p.y()}});
      tokens.push_back(t);
    }
    return tokens;
  }
  // A line; returns its token and (through `node_tokens`) the tokens of its nodes.
  std::string line(const Polyline& points, std::vector<std::string>* node_tokens = nullptr) {
    const std::string t = token("line");
    auto n = nodes(points);
    line_.push_back({{"token", t}, {"node_tokens", n}});
    if (node_tokens) *node_tokens = std::move(n);
    return t;
  }
  // A polygon with `holes`; a closed ring's repeated last point is dropped (nuScenes stores rings open).
  std::string polygon(Polyline ring, const std::vector<Polyline>& holes = {}) {
    auto open = [](Polyline r) {
      if (r.size() >= 2 && (r.front() - r.back()).norm() < 1e-9) r.pop_back();
      return r;
    };
    const std::string t = token("polygon");
    json hole_rows = json::array();
    for (const auto& h : holes) hole_rows.push_back({{"node_tokens", nodes(open(h))}});
    polygon_.push_back({{"token", t}, {"exterior_node_tokens", nodes(open(std::move(ring)))}, {"holes", hole_rows}});
    return t;
  }
  json node_ = json::array(), line_ = json::array(), polygon_ = json::array();

 private:
  std::string location_;
  int64_t counter_ = 0;
};

const char* segment_type(const Divider& d) {
  if (d.color == PaintColor::kYellow)
    return d.double_line ? "DOUBLE_SOLID_YELLOW" : d.dashed ? "DASHED_YELLOW" : "SOLID_YELLOW";
  return d.dashed ? "DASHED_WHITE" : "SOLID_WHITE";
}

// The lane records of one road (left lanes, then right lanes, from the centre line outwards):
// each a polygon between two offset curves, with its from / to edge lines.
void add_lanes(MapBuilder& m, const Road& road, json& lane) {
  auto add_lane = [&](double a, double b) {
    Polyline ring = road.offset_curve(0, road.length(), a);
    const Polyline other = road.offset_curve(0, road.length(), b);
    ring.insert(ring.end(), other.rbegin(), other.rend());
    lane.push_back({{"token", m.token("lane")},
                    {"polygon_token", m.polygon(ring)},
                    {"lane_type", "CAR"},
                    {"from_edge_line_token", m.line({road.point(0, a), road.point(0, b)})},
                    {"to_edge_line_token", m.line({road.point(road.length(), a), road.point(road.length(), b)})},
                    {"left_lane_divider_segments", json::array()},
                    {"right_lane_divider_segments", json::array()}});
  };
  for (int k = 0; k < road.lanes_left; ++k) add_lane((k + 1) * road.lane_width, k * road.lane_width);
  for (int k = 0; k < road.lanes_right; ++k) add_lane(-k * road.lane_width, -(k + 1) * road.lane_width);
}
}  // namespace

json map_expansion_json(const RoadNetwork& network, const std::string& location) {
  MapBuilder m(location);
  json road_segment = json::array(), lane = json::array(), road_divider = json::array(), lane_divider = json::array(),
       ped_crossing = json::array();
  const std::string drivable_token = m.token("drivable_area");
  std::vector<std::string> surface_polygons, road_segment_of_road(network.roads.size());
  for (const auto& s : network.surfaces) {
    const std::string poly = m.polygon(s.polygon.exterior);
    surface_polygons.push_back(poly);
    const std::string t = m.token("road_segment");
    road_segment.push_back({{"token", t},
                            {"polygon_token", poly},
                            {"is_intersection", s.is_intersection},
                            {"drivable_area_token", drivable_token}});
    if (!s.is_intersection && road_segment_of_road[static_cast<size_t>(s.road)].empty()) {
      road_segment_of_road[static_cast<size_t>(s.road)] = t;
    }
  }
  for (const auto& road : network.roads) add_lanes(m, road, lane);
  for (const auto& d : network.dividers) {
    std::vector<std::string> node_tokens;
    const std::string line = m.line(d.line, &node_tokens);
    if (d.kind == DividerKind::kRoad) {
      road_divider.push_back({{"token", m.token("road_divider")},
                              {"line_token", line},
                              {"road_segment_token", road_segment_of_road[static_cast<size_t>(d.road)]}});
    } else {
      json segments = json::array();
      for (const auto& n : node_tokens) segments.push_back({{"node_token", n}, {"segment_type", segment_type(d)}});
      lane_divider.push_back(
          {{"token", m.token("lane_divider")}, {"line_token", line}, {"lane_divider_segments", segments}});
    }
  }
  for (const auto& c : network.crossings) {
    ped_crossing.push_back({{"token", m.token("ped_crossing")},
                            {"polygon_token", m.polygon(c.ring())},
                            {"road_segment_token", road_segment_of_road[static_cast<size_t>(c.road)]}});
  }
  // The record types a real map also has, which the GT does not use (MapTR's neither), and
  // polygons that must not change it: on the main road, a road_segment with a hole lying inside the
  // road surfaces (so the union is the same), a walkway and a car park beside the road, a road
  // block, a stop line and a lane connector; a bow-tie ped_crossing and a bow-tie road_segment that
  // are not valid (left out, as MapTR leaves them out); arcline paths and connectivity of the lanes.
  json road_block = json::array(), walkway = json::array(), stop_line = json::array(), carpark_area = json::array(),
       traffic_light = json::array(), lane_connector = json::array();
  json arcline = json::object(), connectivity = json::object();
  const Road& main = network.roads[0];
  if (main.length() > 40 && !road_segment_of_road[0].empty()) {
    const double s0 = 0.25 * main.length(), w = 0.5 * std::min(main.left_width(), main.right_width());
    auto band = [&](double a, double b, double left, double right) {
      Polyline ring = main.offset_curve(a, b, left);
      const Polyline other = main.offset_curve(a, b, right);
      ring.insert(ring.end(), other.rbegin(), other.rend());
      return ring;
    };
    const std::string holed = m.polygon(band(s0, s0 + 20, w, -w), {band(s0 + 5, s0 + 15, 0.5 * w, -0.5 * w)});
    road_segment.push_back({{"token", m.token("road_segment")},
                            {"polygon_token", holed},
                            {"is_intersection", false},
                            {"drivable_area_token", drivable_token}});
    const std::string block = m.token("road_block");
    road_block.push_back(
        {{"token", block},
         {"polygon_token", m.polygon(band(s0, s0 + 20, main.left_width(), -main.right_width()))},
         {"from_edge_line_token", m.line({main.point(s0, main.left_width()), main.point(s0, -main.right_width())})},
         {"to_edge_line_token",
          m.line({main.point(s0 + 20, main.left_width()), main.point(s0 + 20, -main.right_width())})},
         {"road_segment_token", road_segment_of_road[0]}});
    const double kerb = main.left_width();
    walkway.push_back(
        {{"token", m.token("walkway")}, {"polygon_token", m.polygon(band(s0, s0 + 30, kerb + 3, kerb + 1))}});
    carpark_area.push_back({{"token", m.token("carpark_area")},
                            {"polygon_token", m.polygon(band(s0 + 5, s0 + 25, kerb + 15, kerb + 5))},
                            {"orientation", 0.0},
                            {"road_block_token", block}});
    const std::string stop = m.polygon(band(s0 + 19, s0 + 19.5, 0, -main.right_width()));
    stop_line.push_back({{"token", m.token("stop_line")},
                         {"polygon_token", stop},
                         {"stop_line_type", "TRAFFIC_LIGHT"},
                         {"ped_crossing_tokens", json::array()},
                         {"traffic_light_tokens", json::array()},
                         {"road_block_token", block},
                         {"cue", json::array()}});
    traffic_light.push_back({{"token", m.token("traffic_light")},
                             {"line_token", m.line({main.point(s0 + 20, -main.right_width() - 1),
                                                    main.point(s0 + 20.5, -main.right_width() - 1)})},
                             {"traffic_light_type", "VERTICAL"},
                             {"from_road_block_token", block},
                             {"items", json::array()},
                             {"pose", {{"tx", 0.0}, {"ty", 0.0}, {"tz", 3.0}, {"rx", 0.0}, {"ry", 0.0}, {"rz", 0.0}}}});
    lane_connector.push_back(
        {{"token", m.token("lane_connector")}, {"polygon_token", m.polygon(band(s0, s0 + 10, 0, -w))}});
    // Not valid (self-intersecting): left out of the GT, as MapTR leaves them out.
    const Eigen::Vector2d c = main.point(s0 + 10, 0);
    const Polyline bow_tie{c, c + Eigen::Vector2d(2, 2), c + Eigen::Vector2d(2, 0), c + Eigen::Vector2d(0, 2)};
    ped_crossing.push_back({{"token", m.token("ped_crossing")},
                            {"polygon_token", m.polygon(bow_tie)},
                            {"road_segment_token", road_segment_of_road[0]}});
    road_segment.push_back({{"token", m.token("road_segment")},
                            {"polygon_token", m.polygon(bow_tie)},
                            {"is_intersection", false},
                            {"drivable_area_token", drivable_token}});
  }
  // Arcline paths (straight ones along each lane record's edge) and connectivity of the lanes.
  for (size_t i = 0; i < lane.size(); ++i) {
    const std::string t = lane[i]["token"];
    arcline[t] = json::array({{{"start_pose", {0.0, 0.0, 0.0}},
                               {"end_pose", {10.0, 0.0, 0.0}},
                               {"shape", "LSR"},
                               {"radius", 999.0},
                               {"segment_length", {0.0, 10.0, 0.0}}}});
    connectivity[t] = {{"incoming", i > 0 ? json::array({lane[i - 1]["token"]}) : json::array()},
                       {"outgoing", i + 1 < lane.size() ? json::array({lane[i + 1]["token"]}) : json::array()}};
  }
  json out;
  out["version"] = "1.3";
  out["canvas_edge"] = {std::ceil(network.max_corner.x() + 100.0), std::ceil(network.max_corner.y() + 100.0)};
  out["node"] = m.node_;
  out["line"] = m.line_;
  out["polygon"] = m.polygon_;
  out["road_segment"] = road_segment;
  out["lane"] = lane;
  out["road_divider"] = road_divider;
  out["lane_divider"] = lane_divider;
  out["ped_crossing"] = ped_crossing;
  out["drivable_area"] = json::array({{{"token", drivable_token}, {"polygon_tokens", surface_polygons}}});
  out["road_block"] = road_block;
  out["walkway"] = walkway;
  out["stop_line"] = stop_line;
  out["carpark_area"] = carpark_area;
  out["traffic_light"] = traffic_light;
  out["lane_connector"] = lane_connector;
  out["arcline_path_3"] = arcline;
  out["connectivity"] = connectivity;
  return out;
}

}  // namespace flexmap::data::synthetic
