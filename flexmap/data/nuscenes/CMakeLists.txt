# nuScenes from the raw release: v1.0 tables, map expansion, index, GT, preflight (docs/datasets.md).
flexmap_area(data_nuscenes
  SOURCES
    token.cpp
    table_reader.cpp
    tables.cpp
    map_expansion.cpp
    nuscenes_index.cpp
    nuscenes_gt.cpp
    nuscenes_dataset.cpp
    preflight.cpp
    nuscenes_entry.cpp
  DEPS
    flexmap_data flexmap_io flexmap_geometry flexmap_core opencv_core nlohmann_json::nlohmann_json
)
