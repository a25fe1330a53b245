#pragma once
// The nuScenes map expansion (<root>/maps/expansion/<location>.json, version >= 1.3) read into
// the GT pipeline's map layers as MapTR extracts its three classes (docs/datasets.md):
//   dividers      every road_divider and lane_divider line, each its own element;
//   crossings     the ped_crossing polygons (unioned later, in the pipeline);
//   road surfaces the road_segment polygons, and lanes the lane polygons, holes included; the
//                 pipeline unites each layer, then both, and cuts the union's rings into boundaries.
// As MapTR's map explorer, a polygon that is not valid (shapely's is_valid: self-intersecting,
// degenerate) is left out, and, as the devkit's extract_polygon, so are empty holes.
// drivable_area is not used (MapTR does not), nor road_block (unreliable in two locations).
// The file is streamed (io::json::Stream): only nodes, lines and polygons are kept, then resolved.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexmap/geometry/map_elements.h"

namespace flexmap::data::nuscenes {

// An axis-aligned box in the global frame (m).
struct Box {
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
  bool intersects(const Box& o) const {
    return lo.x() <= o.hi.x() && o.lo.x() <= hi.x() && lo.y() <= o.hi.y() && o.lo.y() <= hi.y();
  }
};

class LocationMap {
 public:
  // Reads one map expansion file. Throws flexmap::Error (kInput, naming the file) when it is
  // missing, malformed (line and column), older than 1.3, or refers to a node, line or polygon it
  // does not have. Runs on the calling thread's GEOS context (validity checks).
  static LocationMap load(const std::string& path, int threads = 2);

  const std::string& version() const { return version_; }
  const geometry::MapLayers& layers() const { return layers_; }
  int64_t invalid_polygons() const { return invalid_polygons_; }  // left out
  // The elements whose bounding boxes meet `region` (global frame), in file order per layer:
  // the map around a sample (the GT pipeline clips them to the patch).
  geometry::MapLayers query(const Box& region) const;

 private:
  std::string version_;
  geometry::MapLayers layers_;
  std::vector<Box> divider_boxes_, crossing_boxes_, surface_boxes_, lane_boxes_;
  int64_t invalid_polygons_ = 0;
};

// The map file of a location: <root>/maps/expansion/<location>.json.
std::string map_expansion_path(const std::string& root, const std::string& location);
// The "version" of a map expansion file, read by a structural scan of its top level up to that
// member ("" when it has none). Throws flexmap::Error naming the file when it is missing or malformed.
std::string read_map_version(const std::string& path);
// True for "1.3", "1.10", "2.0"...; false for "1.2", "1.0", malformed text.
bool map_version_supported(const std::string& version);

}  // namespace flexmap::data::nuscenes
