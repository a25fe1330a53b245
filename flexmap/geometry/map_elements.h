#pragma once
// Map elements and step 1 of the ground-truth pipeline (docs/design.md section 2): the raw map layers of
// a dataset (global frame) -> class-tagged elements of the patch around the ego (ego frame).
//
// In the order of operations of MapTR's VectorizedLocalMap (nuScenes):
//   - the patch is the patch_size square around the ego, rotated by the ego's yaw in the global
//     frame; every element is cut by it in the global frame, then moved to the ego frame;
//   - dividers: each divider line cut as a line;
//   - ped crossings: each crossing polygon cut as an area; the union of all of them (unless
//     MapLayers::crossings_merged); every exterior ring of the union and every interior ring (a
//     hole that overlapping crossings enclose) is a crossing, a closed ring;
//   - boundaries: the union of the road surfaces, the union of the lanes, the union of both; its
//     exterior and interior rings are cut as lines to the patch shrunk by kBoundaryInset, so the
//     patch edge never becomes a boundary.
// Zero-width artefacts of the unions (polyline.h, kZeroWidth) are removed from crossing and
// boundary rings before they are cut: sliver rings are dropped, fold-backs taken out. MapTR keeps
// them; this is the one deliberate difference (docs/gt_pipeline.md).
// The map is 2D: heights are dropped and global -> ego uses the ego's x, y and yaw only (MapTR's
// quaternion_yaw), so the patch is the square [-s/2, s/2]^2 of the ego frame, axis-aligned there.
// Ring orientation (as MapTR): exterior rings clockwise, interior rings counter-clockwise.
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
  std::vector<Polygon> road_surfaces;  // nuScenes road_segment, AV2 drivable_area
  std::vector<Polygon> lanes;          // nuScenes lane: unioned on their own, then with the road surfaces
  // false: overlapping crossings are unioned in step 1 (MapTR on nuScenes); true: the dataset has
  // merged them already and each is its own element (AV2: MapTRv2 unions only parallel ones).
  bool crossings_merged = false;
};

// One class-tagged element. The frame is the one the producing function states.
struct MapElement {
  int cls = kDivider;
  Polyline points;    // [K] (x, y), m; a ring when `area` (first point repeated last)
  bool area = false;  // true: a ring of an area (crossing: an exterior or a hole of the union), clipped
                      // as the polygon it encloses, keeping its orientation;
                      // false: a line (divider, boundary piece), clipped as a line
  int source = -1;    // index of the element it was cut from: step 1 gives the index in
                      // MapLayers::dividers for dividers and -1 for the unioned classes;
                      // clip_to_fov gives the index in its input
};

// Boundary rings are cut as lines to the patch shrunk by this much on every side (m), so the edges
// the patch cut into the road polygons are no boundary (MapTR's local_patch, 0.2 m).
constexpr double kBoundaryInset = 0.2;

// A global-frame point in the 2D ego frame: rotation by -yaw about the ego position.
Eigen::Vector2d global_to_ego_2d(const Eigen::Vector2d& p_global, const Rigid3& ego_to_global);

// Step 1: the elements of the patch_size x patch_size (m) square around the ego, ego frame; in
// the output dividers come first (layer order), then crossings, then boundaries.
// Throws flexmap::Error (kInput, prefixed with `context`, e.g. the sample token) on non-finite
// coordinates, rings with fewer than 3 vertices, lines with fewer than 2 points, patch_size <= 0.
std::vector<MapElement> build_patch_elements(const MapLayers& layers, const Rigid3& ego_to_global, double patch_size,
                                             const std::string& context = "");

}  // namespace flexmap::geometry
