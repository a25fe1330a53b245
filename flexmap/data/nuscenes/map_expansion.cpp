#include "flexmap/data/nuscenes/map_expansion.h"

#include <filesystem>
#include <set>
#include <unordered_map>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/data/nuscenes/table_reader.h"
#include "flexmap/geometry/geos_context.h"
#include "flexmap/geometry/geos_ops.h"

namespace flexmap::data::nuscenes {
namespace {

struct NodeRow {
  Token token;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
};
struct LineRow {
  Token token;
  std::vector<Token> nodes;
};
struct PolygonRow {
  Token token;
  std::vector<Token> exterior;
  std::vector<std::vector<Token>> holes;
};
// A layer record that points at one line or polygon.
struct RefRow {
  Token token, target;
};

// The members of a record: { "node_tokens": [...] } (a polygon hole).
std::vector<Token> hole_nodes(RecordReader& r) {
  std::vector<Token> nodes;
  bool seen = false;
  io::json::Cursor& c = r.cursor();
  if (c.peek_type() != io::json::Type::kObject) r.fail_here("field \"holes\": expected a list of objects");
  c.begin_object();
  std::string key;
  for (bool first = true; c.next_key(first, key);) {
    if (key == "node_tokens") {
      nodes = r.tokens();
      seen = true;
    } else {
      c.skip_value();
    }
  }
  if (!seen) r.fail_here("field \"holes\": a hole without \"node_tokens\"");
  return nodes;
}

// Parsers of the layer records: `target_field` names the line or polygon they refer to.
auto ref_parser(const char* target_field) {
  return [target_field](RecordReader& r, RefRow& row) {
    bool t = false, g = false;
    r.members([&](const std::string& k) {
      if (k == "token") return row.token = r.token(), t = true;
      if (k == target_field) return row.target = r.token(), g = true;
      return false;
    });
    r.require(t, "token"), r.require(g, target_field);
    return true;
  };
}

struct RawMap {
  std::string version;
  bool have_version = false;
  std::vector<NodeRow> nodes;
  std::vector<LineRow> lines;
  std::vector<PolygonRow> polygons;
  std::vector<RefRow> road_divider, lane_divider, ped_crossing, road_segment, lane;
};

void read_raw(io::json::Stream& s, RawMap& m, int threads) {
  walk_object(s, "a map expansion object", [&](const std::string& key) {
    if (key == "version") {
      m.version = read_string_value(s, "version");
      m.have_version = true;
    } else if (key == "node") {
      m.nodes = read_records<NodeRow>(
          s,
          [](RecordReader& r, NodeRow& row) {
            bool t = false, x = false, y = false;
            r.members([&](const std::string& name) {
              if (name == "token") return row.token = r.token(), t = true;
              if (name == "x") return row.xy.x() = r.number(), x = true;
              if (name == "y") return row.xy.y() = r.number(), y = true;
              return false;
            });
            r.require(t, "token"), r.require(x, "x"), r.require(y, "y");
            return true;
          },
          threads);
    } else if (key == "line") {
      m.lines = read_records<LineRow>(
          s,
          [](RecordReader& r, LineRow& row) {
            bool t = false, n = false;
            r.members([&](const std::string& name) {
              if (name == "token") return row.token = r.token(), t = true;
              if (name == "node_tokens") return row.nodes = r.tokens(), n = true;
              return false;
            });
            r.require(t, "token"), r.require(n, "node_tokens");
            return true;
          },
          threads);
    } else if (key == "polygon") {
      m.polygons = read_records<PolygonRow>(
          s,
          [](RecordReader& r, PolygonRow& row) {
            bool t = false, e = false;
            r.members([&](const std::string& name) {
              if (name == "token") return row.token = r.token(), t = true;
              if (name == "exterior_node_tokens") return row.exterior = r.tokens(), e = true;
              if (name == "holes") {
                io::json::Cursor& c = r.cursor();
                if (c.peek_type() != io::json::Type::kArray) r.fail_here("field \"holes\": expected a list");
                c.begin_array();
                for (bool f = true; c.next_element(f);) row.holes.push_back(hole_nodes(r));
                return true;
              }
              return false;
            });
            r.require(t, "token"), r.require(e, "exterior_node_tokens");
            return true;
          },
          threads);
    } else if (key == "road_divider" || key == "lane_divider") {
      (key == "road_divider" ? m.road_divider : m.lane_divider) =
          read_records<RefRow>(s, ref_parser("line_token"), threads);
    } else if (key == "ped_crossing" || key == "road_segment" || key == "lane") {
      auto& rows = key == "ped_crossing" ? m.ped_crossing : key == "road_segment" ? m.road_segment : m.lane;
      rows = read_records<RefRow>(s, ref_parser("polygon_token"), threads);
    } else {
      s.skip_value();
    }
    return true;
  });
  if (!s.at_end()) throw io::json::SyntaxError(s.offset(), "unexpected text after the map");
}

Box box_of(const geometry::Polyline& points) {
  Box b;
  b.lo = b.hi = points.front();
  for (const auto& p : points) {
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  }
  return b;
}

}  // namespace

bool map_version_supported(const std::string& version) {
  const auto dot = version.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 >= version.size()) return false;
  for (size_t i = 0; i < version.size(); ++i) {
    if (i != dot && (version[i] < '0' || version[i] > '9')) return false;
  }
  if (version.size() > 12) return false;
  const long major = std::stol(version.substr(0, dot)), minor = std::stol(version.substr(dot + 1));
  return major > 1 || (major == 1 && minor >= 3);
}

std::string read_map_version(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw input_error(path, "missing map expansion file");
  io::json::Stream s = io::json::Stream::open_file(path);
  std::string version;
  try {
    // The scan stops at "version"; the members before it are skipped structurally (not parsed).
    walk_object(s, "a map expansion object", [&](const std::string& key) {
      if (key != "version") {
        s.skip_value();
        return true;
      }
      version = read_string_value(s, "version");
      return false;
    });
    return version;
  } catch (const io::json::SyntaxError& e) {
    throw_table_error(s, path, e);
  }
}

std::string map_expansion_path(const std::string& root, const std::string& location) {
  return root + "/maps/expansion/" + location + ".json";
}

LocationMap LocationMap::load(const std::string& path, int threads) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw input_error(path,
                      "missing map expansion file (nuScenes-map-expansion-v1.3 unpacks into <root>/maps/expansion/)");
  }
  io::json::Stream stream = io::json::Stream::open_file(path);
  RawMap raw;
  try {
    read_raw(stream, raw, threads);
  } catch (const io::json::SyntaxError& e) {
    throw_table_error(stream, path, e);
  }
  if (!raw.have_version) throw input_error(path, "no \"version\": map expansion 1.3 or later is needed");
  if (!map_version_supported(raw.version)) {
    throw input_error(path, "map expansion version " + raw.version +
                                " is not supported: FlexMap needs 1.3 or later (nuScenes-map-expansion-v1.3)");
  }
  std::unordered_map<Token, Eigen::Vector2d, TokenHash> nodes;
  nodes.reserve(raw.nodes.size());
  for (const auto& n : raw.nodes) {
    if (!nodes.emplace(n.token, n.xy).second) throw input_error(path, "node: duplicate token " + n.token.str());
  }
  auto points = [&](const std::vector<Token>& tokens, const std::string& what) {
    geometry::Polyline out;
    out.reserve(tokens.size());
    for (const auto& t : tokens) {
      const auto it = nodes.find(t);
      if (it == nodes.end()) throw input_error(path, what + " refers to an unknown node " + t.str());
      out.push_back(it->second);
    }
    return out;
  };
  std::unordered_map<Token, const LineRow*, TokenHash> lines;
  for (const auto& l : raw.lines) {
    if (!lines.emplace(l.token, &l).second) throw input_error(path, "line: duplicate token " + l.token.str());
  }
  std::unordered_map<Token, const PolygonRow*, TokenHash> polygons;
  for (const auto& p : raw.polygons) {
    if (!polygons.emplace(p.token, &p).second) throw input_error(path, "polygon: duplicate token " + p.token.str());
  }
  auto polygon = [&](const RefRow& ref, const std::string& layer) {
    const auto it = polygons.find(ref.target);
    if (it == polygons.end()) {
      throw input_error(path, layer + " " + ref.token.str() + " refers to an unknown polygon " + ref.target.str());
    }
    const std::string what = "polygon " + ref.target.str();
    geometry::Polygon out;
    out.exterior = geometry::close_ring(points(it->second->exterior, what));
    // As the devkit's extract_polygon: only non-empty holes.
    for (const auto& h : it->second->holes) {
      if (!h.empty()) out.holes.push_back(geometry::close_ring(points(h, what + " (a hole)")));
    }
    return out;
  };
  // As MapTR's map explorer: a polygon that is not valid (shapely's is_valid) is left out.
  const geometry::GeosContext& geos = geometry::thread_geos_context();
  int64_t invalid = 0;
  auto add_polygon = [&](const RefRow& ref, const std::string& layer, std::vector<geometry::Polygon>& to,
                         std::vector<Box>& boxes) {
    geometry::Polygon p = polygon(ref, layer);
    if (p.exterior.size() < 4 || !geometry::is_valid_polygon(geos, p)) {
      ++invalid;
      return;
    }
    boxes.push_back(box_of(p.exterior));
    to.push_back(std::move(p));
  };
  LocationMap map;
  map.version_ = raw.version;
  for (const auto* layer : {&raw.road_divider, &raw.lane_divider}) {
    const std::string name = layer == &raw.road_divider ? "road_divider" : "lane_divider";
    for (const auto& ref : *layer) {
      const auto it = lines.find(ref.target);
      if (it == lines.end()) {
        throw input_error(path, name + " " + ref.token.str() + " refers to an unknown line " + ref.target.str());
      }
      geometry::Polyline line = points(it->second->nodes, "line " + ref.target.str());
      if (line.size() < 2) continue;  // a degenerate line is empty in shapely, and MapTR skips it
      map.divider_boxes_.push_back(box_of(line));
      map.layers_.dividers.push_back(std::move(line));
    }
  }
  for (const auto& ref : raw.ped_crossing) add_polygon(ref, "ped_crossing", map.layers_.crossings, map.crossing_boxes_);
  for (const auto& ref : raw.road_segment)
    add_polygon(ref, "road_segment", map.layers_.road_surfaces, map.surface_boxes_);
  for (const auto& ref : raw.lane) add_polygon(ref, "lane", map.layers_.lanes, map.lane_boxes_);
  map.invalid_polygons_ = invalid;
  if (invalid > 0) spdlog::info("{}: {} invalid polygons left out (as MapTR does)", path, invalid);
  return map;
}

geometry::MapLayers LocationMap::query(const Box& region) const {
  geometry::MapLayers out;
  for (size_t i = 0; i < layers_.dividers.size(); ++i) {
    if (divider_boxes_[i].intersects(region)) out.dividers.push_back(layers_.dividers[i]);
  }
  for (size_t i = 0; i < layers_.crossings.size(); ++i) {
    if (crossing_boxes_[i].intersects(region)) out.crossings.push_back(layers_.crossings[i]);
  }
  for (size_t i = 0; i < layers_.road_surfaces.size(); ++i) {
    if (surface_boxes_[i].intersects(region)) out.road_surfaces.push_back(layers_.road_surfaces[i]);
  }
  for (size_t i = 0; i < layers_.lanes.size(); ++i) {
    if (lane_boxes_[i].intersects(region)) out.lanes.push_back(layers_.lanes[i]);
  }
  return out;
}

}  // namespace flexmap::data::nuscenes
