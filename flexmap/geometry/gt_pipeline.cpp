#include "flexmap/geometry/gt_pipeline.h"

#include <algorithm>
#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/geometry/geos_ops.h"
#include "flexmap/geometry/view_frame.h"

namespace flexmap::geometry {
namespace {

void check_element(const MapElement& e, size_t index, const std::string& where) {
  if (e.cls < 0 || e.cls >= kNumClasses) {
    throw input_error(where + ": element " + std::to_string(index),
                      "class id " + std::to_string(e.cls) + " is not 0, 1 or 2");
  }
  check_polyline(e.points, where + ": element " + std::to_string(index), e.area ? 3 : 2);
}

// Cuts every element to `clip` (lines as lines, areas as polygons).
// reindex: source = index in `elements`; otherwise the source is kept.
std::vector<MapElement> clip_all(const std::vector<MapElement>& elements, const GEOSGeometry* clip,
                                 const std::string& where, bool reindex) {
  const GeosContext& ctx = thread_geos_context();
  std::vector<MapElement> out;
  for (size_t i = 0; i < elements.size(); ++i) {
    const MapElement& e = elements[i];
    check_element(e, i, where);
    const int source = reindex ? static_cast<int>(i) : e.source;
    std::vector<Polyline> pieces =
        e.area ? clip_area(ctx, Polygon{e.points, {}}, clip) : clip_line(ctx, e.points, clip);
    for (Polyline& piece : pieces) out.push_back(MapElement{e.cls, std::move(piece), e.area, source});
  }
  return out;
}

void check_bev_range(const std::vector<double>& r) {
  if (r.size() != 4 || !std::all_of(r.begin(), r.end(), [](double v) { return std::isfinite(v); }) || !(r[0] < r[2]) ||
      !(r[1] < r[3])) {
    throw input_error("bev_range", "must be finite [x_min, y_min, x_max, y_max] with x_min < x_max, y_min < y_max");
  }
}

// Half side (m) of the square that bounds the FOV region: holds the patch and bev_range around the
// ego (bev_range rotated in any direction) with the camera offset added.
double fov_half_extent(const CameraModel& camera, const GtOptions& options) {
  double bev = 0;
  for (double v : options.bev_range()) bev = std::max(bev, std::abs(v));
  return camera.center_ego().head<2>().norm() + std::max(0.5 * options.patch_size(), std::sqrt(2.0) * bev) + 1.0;
}

}  // namespace

std::vector<MapElement> clip_to_fov(const std::vector<MapElement>& elements, const CameraModel& camera,
                                    double half_extent) {
  const std::string where = camera.name.empty() ? "FOV clip" : camera.name + ": FOV clip";
  const Polyline region = fov_region(camera, half_extent);
  if (region.empty()) {
    for (size_t i = 0; i < elements.size(); ++i) check_element(elements[i], i, where);
    return {};
  }
  const GeosContext& ctx = thread_geos_context();
  const GeomPtr clip = make_polygon(ctx, Polygon{region, {}});
  return clip_all(elements, clip.get(), where, true);
}

std::vector<MapElement> rotate_to_view(const std::vector<MapElement>& elements, const Eigen::Matrix2d& ego_to_view) {
  if (!ego_to_view.allFinite()) throw input_error("view rotation", "non-finite entry");
  std::vector<MapElement> out;
  out.reserve(elements.size());
  for (const MapElement& e : elements) {
    out.push_back(MapElement{e.cls, transform_points(e.points, ego_to_view), e.area, e.source});
  }
  return out;
}

std::vector<ViewElement> crop_to_range(const std::vector<MapElement>& elements, const std::vector<double>& bev_range,
                                       double min_piece_length) {
  check_bev_range(bev_range);
  if (!std::isfinite(min_piece_length) || min_piece_length < 0) {
    throw input_error("min_piece_length", "must be >= 0");
  }
  const GeosContext& ctx = thread_geos_context();
  const GeomPtr box = make_box(ctx, bev_range[0], bev_range[1], bev_range[2], bev_range[3]);
  std::vector<ViewElement> out;
  for (MapElement& piece : clip_all(elements, box.get(), "bev_range crop", false)) {
    if (polyline_length(piece.points) < min_piece_length) continue;
    ViewElement v{piece.cls, std::move(piece.points), piece.area, piece.source};
    if (!piece.area) v.closed = is_closed(v.points, 1e-9);  // an area piece keeps its ring's orientation
    out.push_back(std::move(v));
  }
  return out;
}

void resample_elements(std::vector<ViewElement>& elements, int64_t num_points) {
  for (size_t i = 0; i < elements.size(); ++i) {
    const std::string where = "resample element " + std::to_string(i);
    ViewElement& e = elements[i];
    e.points = e.closed ? resample_ring(e.points, num_points, where) : resample_by_length(e.points, num_points, where);
  }
}

std::vector<ViewElement> ego_elements_to_view(const std::vector<MapElement>& ego_elements, const CameraModel& camera,
                                              const GtOptions& options) {
  const std::vector<MapElement> visible = clip_to_fov(ego_elements, camera, fov_half_extent(camera, options));
  return crop_to_range(rotate_to_view(visible, ego_to_view(camera)), options.bev_range(), options.min_piece_length());
}

std::vector<ViewElement> build_view_gt(const MapLayers& layers, const Rigid3& ego_to_global, const CameraModel& camera,
                                       const GtOptions& options, int64_t num_points, const std::string& context) {
  return build_views_gt(layers, ego_to_global, {camera}, options, num_points, context).front();
}

std::vector<std::vector<ViewElement>> build_views_gt(const MapLayers& layers, const Rigid3& ego_to_global,
                                                     const std::vector<CameraModel>& cameras, const GtOptions& options,
                                                     int64_t num_points, const std::string& context) {
  if (num_points < 2) throw input_error(context.empty() ? "GT" : context, "num_points must be >= 2");
  const std::vector<MapElement> patch = build_patch_elements(layers, ego_to_global, options.patch_size(), context);
  std::vector<std::vector<ViewElement>> out;
  out.reserve(cameras.size());
  for (const CameraModel& camera : cameras) {
    try {
      std::vector<ViewElement> view = ego_elements_to_view(patch, camera, options);
      resample_elements(view, num_points);
      out.push_back(std::move(view));
    } catch (const Error& e) {
      throw context.empty() ? e : e.with_context(context);
    }
  }
  return out;
}

}  // namespace flexmap::geometry
