#pragma once
// The map around one AV2 sample as MapTRv2's AV2 converter extracts its three classes
// (docs/datasets.md, "Argoverse 2 ground truth"), moved into the sample's ego frame; step 1 of the
// shared GT pipeline then cuts the patch and steps 2-4 make the ring cameras' view GT.
//
// Frames and heights: the map is 3-D (city frame). Every point goes through the full inverse of
// city_SE3_egovehicle (roll, pitch and height included), then z is dropped: the elements lie on
// the ego's ground plane, where the view frames are. (MapTRv2 does the same transform and keeps z
// for its 3-D GT; the patch is cut here in the ego frame, not as a yaw-rotated box in the city.)
//
// Dividers: the lanes near the patch (their polygon, right boundary + reversed left boundary, is
// valid and meets the patch) that are not in an intersection give their left boundary when they
// have a left neighbour and their right boundary when they have a right neighbour (the mark type
// is not used). A boundary shared with a neighbour is kept once (the neighbour's right entry
// goes when a left entry points to it, then a left entry when a remaining right entry points to
// it). Each side's boundaries are chained: a directed graph over their vertices rounded to 1 mm,
// edges along each boundary and from a predecessor's end to its successor's start, and every
// simple path from a vertex without predecessors to one without successors is a divider,
// simplified by 0.2 m (topology kept). Pieces cut to the patch are de-duplicated: a piece goes
// when its 1 m flat-ended buffer overlaps an earlier kept piece's with IoU >= 0.9.
// Crossings: the polygon edge1[0], edge1[-1], edge2[-1], edge2[0]; invalid ones dropped; cut to
// the patch; a crossing whose bounding box meets an earlier one's and whose direction (the long
// side of its minimum rotated rectangle) is parallel to it (1 - |cos| < 0.01) is unioned into it.
// Each polygon part is its own element (MapLayers::crossings_merged: no further union).
// Boundaries: the valid drivable areas, unioned by step 1, exterior and hole rings cut as lines.
#include <cstdint>
#include <string>
#include <vector>

#include "flexmap/data/av2/map_archive.h"
#include "flexmap/geometry/map_elements.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::data::av2 {

struct Av2Layers {
  geometry::MapLayers layers;  // ego frame (2-D); step 1 takes them with the identity pose
  int64_t invalid_lanes = 0, invalid_crossings = 0, invalid_areas = 0;  // left out (not valid polygons)
  int64_t divider_paths = 0;                                            // before de-duplication
};

// Graphs with more simple paths than this, or whose search takes more steps, are refused (a
// corrupt map; a real log has tens of paths around a sample).
constexpr int64_t kMaxDividerPaths = 20000;
constexpr int64_t kMaxDividerSteps = 2000000;

// The map elements of `map` around the ego pose (ego -> city) that can reach the patch_size
// square, in the ego frame. Throws flexmap::Error (kInput) naming `context` (the sample) and the
// map file, e.g. for a divider graph beyond kMaxDividerPaths. Uses the calling thread's GEOS context.
Av2Layers extract_av2_layers(const Av2Map& map, const geometry::Rigid3& ego_to_city, double patch_size,
                             const std::string& context = "");

// Step 1 for an AV2 sample: the patch elements (ego frame) of build_patch_elements on the layers
// above. `context` (the sample) prefixes errors.
std::vector<geometry::MapElement> av2_patch_elements(const Av2Map& map, const geometry::Rigid3& ego_to_city,
                                                     double patch_size, const std::string& context = "");

}  // namespace flexmap::data::av2
