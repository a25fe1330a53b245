#pragma once
// The ground-truth pipeline (docs/design.md section 2), one implementation for every dataset, the
// synthetic world and the evaluator:
//   1. map layers (global) -> elements of the patch around the ego (ego frame)   build_patch_elements
//   2. clip to the camera's horizontal FOV (region built in the camera frame)    clip_to_fov
//   3. rotate into the camera's view frame                                        rotate_to_view
//   4. crop to bev_range, drop pieces shorter than min_piece_length              crop_to_range
//      and resample each element to P points by arc length                       resample_elements
// Clip rules: crossings (MapElement::area) are clipped as polygons, so their visible part stays a
// closed ring; dividers and boundary rings are clipped as lines, so a clip edge never becomes a
// boundary. A line piece that is a closed loop after all cuts (a boundary ring wholly in view)
// is reported as closed, like MapTR's `coords[0] == coords[-1]` test.
// Every function is thread-safe (one GEOS context per thread).
#include <string>
#include <vector>

#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/gt_options.h"
#include "flexmap/geometry/map_elements.h"
#include "flexmap/geometry/polyline.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::geometry {

// One element of one view, view frame (m).
struct ViewElement {
  int cls = kDivider;
  Polyline points;      // [K] (x, y) m; closed elements repeat the first point last
  bool closed = false;  // a ring: crossings always, a boundary loop wholly in view
  int source = -1;      // index of the ego-frame element it was cut from
};

// Step 2: each element cut to the camera's visible region (ego frame). `half_extent` (m) bounds the
// region (see fov_region); it must cover every element that matters. Pieces keep cls and area;
// their source is the index of the element in `elements`.
std::vector<MapElement> clip_to_fov(const std::vector<MapElement>& elements, const CameraModel& camera,
                                    double half_extent);

// Step 3: ego -> view rotation of every element (ego_to_view(camera)).
std::vector<MapElement> rotate_to_view(const std::vector<MapElement>& elements, const Eigen::Matrix2d& ego_to_view);

// Step 4a: cut to bev_range = [x_min, y_min, x_max, y_max] (view frame, m); drops pieces shorter than
// min_piece_length (m; a ring's length is its perimeter). Pieces keep cls and source; a crossing
// piece keeps the orientation of its ring (exteriors clockwise, holes counter-clockwise).
std::vector<ViewElement> crop_to_range(const std::vector<MapElement>& elements, const std::vector<double>& bev_range,
                                       double min_piece_length);

// Step 4b: every element resampled to num_points points by arc length (rings over the closed loop,
// first point repeated last; see polyline.h).
void resample_elements(std::vector<ViewElement>& elements, int64_t num_points);

// Steps 2-4a for elements already in the ego frame: GT patch elements, or an external method's
// ego-frame predictions in the evaluator (docs/design.md 4.1). `source` of the result indexes `ego_elements`.
std::vector<ViewElement> ego_elements_to_view(const std::vector<MapElement>& ego_elements, const CameraModel& camera,
                                              const GtOptions& options);

// The whole pipeline for one camera: steps 1-4, resampled to num_points (options.num_points() for
// training, options.eval_num_points() for evaluation). `context` (e.g. the sample token) prefixes errors.
std::vector<ViewElement> build_view_gt(const MapLayers& layers, const Rigid3& ego_to_global, const CameraModel& camera,
                                       const GtOptions& options, int64_t num_points, const std::string& context = "");

// The same for several cameras of one sample (step 1 runs once): [cameras.size()] element lists.
std::vector<std::vector<ViewElement>> build_views_gt(const MapLayers& layers, const Rigid3& ego_to_global,
                                                     const std::vector<CameraModel>& cameras, const GtOptions& options,
                                                     int64_t num_points, const std::string& context = "");

}  // namespace flexmap::geometry
