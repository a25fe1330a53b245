#pragma once
// Map elements and step 1 of the ground-truth pipeline (docs/design.md section 2): the raw map layers of
// a dataset (global frame) -> class-tagged elements of the 120 m patch around the ego (ego frame).
//
// As MapTR's VectorizedLocalMap:
//   - dividers: each divider line clipped as a line to the patch;
//   - ped crossings: each crossing polygon clipped to the patch, overlapping ones unioned (unless
//     MapLayers::crossings_merged), and the exterior ring of every part kept as a closed ring
//     (holes dropped);
//   - boundaries: the union of the road-surface polygons; its exterior and interior rings are
//     clipped as lines, so the patch edge never becomes a boundary.
// The map is 2D: heights are dropped and global -> ego uses the ego's x, y and yaw only (MapTR's
// quaternion_yaw), so the patch is the square [-s/2, s/2]^2 of the ego frame, axis-aligned there.
// Ring orientation (as MapTR): crossing exteriors and boundary exteriors clockwise, boundary
// holes counter-clockwise.
#include <string>
#include <vector>

#include "flexmap/geometry/polyline.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::geometry {

// Class ids (docs/design.md section 2).
constexpr int kDivider = 0;
constexpr int kPedCrossing = 1;
constexpr int kBoundary = 2;
constexpr int kNumClasses = 3;
// "divider", "ped_crossing", "boundary"; throws flexmap::Error for any other id.
const char* class_name(int cls);

// The raw map around a sample, global frame (x, y in m).
struct MapLayers {
  std::vector<Polyline> dividers;      // lane and road dividers (lines)
  std::vector<Polygon> crossings;      // pedestrian crossing polygons
  std::vector<Polygon> road_surfaces;  // nuScenes road_segment + lane, AV2 drivable_area
  // false: overlapping crossings are unioned in step 1 (MapTR on nuScenes); true: the dataset has
  // merged them already and each is its own element (AV2: MapTRv2 unions only parallel ones).
  bool crossings_merged = false;
};

// One class-tagged element. The frame is the one the producing function states.
struct MapElement {
  int cls = kDivider;
  Polyline points;    // [K] (x, y), m; a ring when `area` (first point repeated last)
  bool area = false;  // true: exterior ring of an area (crossing), clipped as a polygon;
                      // false: a line (divider, boundary piece), clipped as a line
  int source = -1;    // index of the element it was cut from: step 1 gives the index in
                      // MapLayers::dividers for dividers and -1 for the unioned classes;
                      // clip_to_fov gives the index in its input
};

// Distance (m) outside the patch to which road polygons are cut before their union; the cut edges
// lie this far outside the patch and disappear when the rings are clipped to the patch.
constexpr double kBoundaryCutMargin = 1.0;

// A global-frame point in the 2D ego frame: rotation by -yaw about the ego position.
Eigen::Vector2d global_to_ego_2d(const Eigen::Vector2d& p_global, const Rigid3& ego_to_global);

// Step 1: the elements of the patch_size x patch_size (m) square around the ego, ego frame.
// Throws flexmap::Error (kInput, prefixed with `context`, e.g. the sample token) on non-finite
// coordinates, rings with fewer than 3 vertices, lines with fewer than 2 points, patch_size <= 0.
std::vector<MapElement> build_patch_elements(const MapLayers& layers, const Rigid3& ego_to_global, double patch_size,
                                             const std::string& context = "");

}  // namespace flexmap::geometry
