# The data core (docs/design.md section 5): the dataset interface, scene layout, batch sampler, GT
# cache and image loading; then each dataset as a library of its own above it, and the registry
# (the factory over them) above the datasets.
flexmap_area(data
  SOURCES
    scene_layout.cpp
    dataset.cpp
    dataset_index.cpp
    batch_sampler.cpp
    image_loader.cpp
    gt_cache.cpp
    gt_cache_build.cpp
    cached_gt_dataset.cpp
  DEPS
    flexmap_geometry flexmap_io flexmap_core opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
)
add_subdirectory(synthetic)
add_subdirectory(nuscenes)
add_subdirectory(av2)
add_subdirectory(registry)
