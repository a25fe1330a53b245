# The built-in procedural world (docs/synthetic_world.md) and its writers in nuScenes and AV2 format.
flexmap_area(data_synthetic
  SOURCES
    road_network.cpp
    trajectory.cpp
    rigs.cpp
    ground_texture.cpp
    renderer.cpp
    synthetic_dataset.cpp
    sample_drawing.cpp
    nuscenes_writer.cpp
    nuscenes_map_writer.cpp
    av2_writer.cpp
    synthetic_entry.cpp
  DEPS
    flexmap_data flexmap_io flexmap_geometry flexmap_core opencv_core opencv_imgproc opencv_imgcodecs
    nlohmann_json::nlohmann_json
)
