flexmap_area(geometry
  SOURCES
    transform.cpp
    patch_frame.cpp
    camera.cpp
    polyline.cpp
    geos_context.cpp
    geos_ops.cpp
    map_elements.cpp
    view_frame.cpp
    gt_pipeline.cpp
  DEPS
    flexmap_core Eigen3::Eigen GEOS::geos_c
)
# Only the reentrant GEOS API may be used here (several threads run the pipeline).
target_compile_definitions(flexmap_geometry PRIVATE GEOS_USE_ONLY_R_API)
