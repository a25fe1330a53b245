#pragma once
// The vector map of one AV2 log (<log>/map/log_map_archive_*.json): lane segments, pedestrian
// crossings and drivable areas keyed by id, points {x, y, z} in the city frame (m). Kept in file
// order (MapTRv2's extraction depends on it: av2_map_gt.h). The raster files (ground height,
// Sim2 to the raster) are not used.
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace flexmap::data::av2 {

using Points3 = std::vector<Eigen::Vector3d>;

struct LaneSegment {
  int64_t id = 0;
  bool is_intersection = false;
  std::string lane_type;  // VEHICLE, BIKE, BUS
  Points3 left, right;    // left_lane_boundary, right_lane_boundary (in the direction of travel)
  std::string left_mark, right_mark;
  std::optional<int64_t> left_neighbor, right_neighbor;
  std::vector<int64_t> predecessors, successors;
};

struct PedCrossing {
  int64_t id = 0;
  Points3 edge1, edge2;  // the two long edges
};

struct DrivableArea {
  int64_t id = 0;
  Points3 boundary;  // area_boundary (a ring; closed or not)
};

// Files larger than this are refused before parsing (a log's archive is ~0.2-2 MB).
constexpr int64_t kMaxMapArchiveBytes = int64_t{256} << 20;

struct Av2Map {
  std::string file;
  std::vector<LaneSegment> lanes;
  std::vector<PedCrossing> crossings;
  std::vector<DrivableArea> areas;
  std::unordered_map<int64_t, size_t> lane_index;  // id -> position in lanes

  // Throws flexmap::Error (kInput) naming the file and the element ("lane_segments/<id>: ...")
  // for malformed JSON, a missing or mistyped member, a non-finite coordinate, a boundary of
  // fewer than 2 points, an area of fewer than 3, a repeated id.
  static Av2Map load(const std::string& path);
  static Av2Map parse(const std::string& text, const std::string& source);

  const LaneSegment* lane(int64_t id) const;  // nullptr when the map has no such lane
};

}  // namespace flexmap::data::av2
