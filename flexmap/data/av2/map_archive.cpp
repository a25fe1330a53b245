#include "flexmap/data/av2/map_archive.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "flexmap/core/error.h"

namespace flexmap::data::av2 {
namespace {

using Json = nlohmann::ordered_json;

const Json& member(const Json& object, const char* key, const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) throw input_error(where, std::string("no member '") + key + "'");
  return *it;
}

int64_t id_value(const Json& v, const std::string& where) {
  if (!v.is_number_integer()) throw input_error(where, "an integer id is expected, got " + std::string(v.type_name()));
  return v.get<int64_t>();
}

Points3 points(const Json& object, const char* key, size_t min_points, const std::string& where) {
  const Json& list = member(object, key, where);
  const std::string at = where + ": " + key;
  if (!list.is_array()) throw input_error(at, "a list of points is expected");
  Points3 out;
  out.reserve(list.size());
  for (size_t i = 0; i < list.size(); ++i) {
    const Json& p = list[i];
    const std::string pt = at + "[" + std::to_string(i) + "]";
    if (!p.is_object()) throw input_error(pt, "a point {x, y, z} is expected");
    Eigen::Vector3d v;
    int k = 0;
    for (const char* axis : {"x", "y", "z"}) {
      const Json& c = member(p, axis, pt);
      if (!c.is_number()) throw input_error(pt, std::string(axis) + " is not a number");
      v[k++] = c.get<double>();
    }
    if (!v.allFinite()) throw input_error(pt, "a coordinate is not finite");
    out.push_back(v);
  }
  if (out.size() < min_points) {
    throw input_error(at, std::to_string(out.size()) + " points (at least " + std::to_string(min_points) + " needed)");
  }
  return out;
}

std::optional<int64_t> optional_id(const Json& object, const char* key, const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return std::nullopt;
  return id_value(*it, where + ": " + key);
}

std::vector<int64_t> id_list(const Json& object, const char* key, const std::string& where) {
  const auto it = object.find(key);
  std::vector<int64_t> out;
  if (it == object.end() || it->is_null()) return out;
  if (!it->is_array()) throw input_error(where + ": " + key, "a list of ids is expected");
  for (const Json& v : *it) out.push_back(id_value(v, where + ": " + key));
  return out;
}

std::string text(const Json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->is_string() ? it->get<std::string>() : std::string();
}

// The elements of one layer: an object keyed by id (the release), or a list.
template <class F> void for_each_element(const Json& root, const char* layer, const std::string& source, F&& f) {
  const auto it = root.find(layer);
  if (it == root.end()) throw input_error(source, std::string("no '") + layer + "' layer");
  if (!it->is_object() && !it->is_array()) throw input_error(source, std::string("'") + layer + "' is not an object");
  for (auto e = it->begin(); e != it->end(); ++e) {
    const std::string where =
        source + ": " + layer + "/" + (it->is_object() ? e.key() : std::to_string(e - it->begin()));
    if (!e->is_object()) throw input_error(where, "an object is expected");
    f(*e, where);
  }
}

}  // namespace

Av2Map Av2Map::parse(const std::string& content, const std::string& source) {
  Json root;
  try {
    root = Json::parse(content);
  } catch (const Json::exception& e) {  // parse_error, or out_of_range for a number beyond double
    throw input_error(source, std::string("malformed JSON: ") + e.what());
  }
  if (!root.is_object()) throw input_error(source, "a JSON object is expected");
  Av2Map map;
  map.file = source;
  for_each_element(root, "lane_segments", source, [&](const Json& e, const std::string& where) {
    LaneSegment l;
    l.id = id_value(member(e, "id", where), where + ": id");
    const Json& inter = member(e, "is_intersection", where);
    if (!inter.is_boolean()) throw input_error(where, "is_intersection is not a bool");
    l.is_intersection = inter.get<bool>();
    l.lane_type = text(e, "lane_type");
    l.left = points(e, "left_lane_boundary", 2, where);
    l.right = points(e, "right_lane_boundary", 2, where);
    l.left_mark = text(e, "left_lane_mark_type");
    l.right_mark = text(e, "right_lane_mark_type");
    l.left_neighbor = optional_id(e, "left_neighbor_id", where);
    l.right_neighbor = optional_id(e, "right_neighbor_id", where);
    l.predecessors = id_list(e, "predecessors", where);
    l.successors = id_list(e, "successors", where);
    if (!map.lane_index.emplace(l.id, map.lanes.size()).second) throw input_error(where, "a repeated lane id");
    map.lanes.push_back(std::move(l));
  });
  for_each_element(root, "pedestrian_crossings", source, [&](const Json& e, const std::string& where) {
    PedCrossing c;
    c.id = id_value(member(e, "id", where), where + ": id");
    c.edge1 = points(e, "edge1", 2, where);
    c.edge2 = points(e, "edge2", 2, where);
    map.crossings.push_back(std::move(c));
  });
  for_each_element(root, "drivable_areas", source, [&](const Json& e, const std::string& where) {
    DrivableArea a;
    a.id = id_value(member(e, "id", where), where + ": id");
    a.boundary = points(e, "area_boundary", 3, where);
    map.areas.push_back(std::move(a));
  });
  return map;
}

Av2Map Av2Map::load(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw input_error(path, "cannot read the map archive: " + ec.message());
  if (size > static_cast<uintmax_t>(kMaxMapArchiveBytes)) {
    throw input_error(path, "a map archive of " + std::to_string(size) + " bytes is beyond the limit of " +
                                std::to_string(kMaxMapArchiveBytes));
  }
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  if (!in) throw input_error(path, "cannot read the map archive");
  return parse(s.str(), path);
}

const LaneSegment* Av2Map::lane(int64_t id) const {
  const auto it = lane_index.find(id);
  return it == lane_index.end() ? nullptr : &lanes[it->second];
}

}  // namespace flexmap::data::av2
