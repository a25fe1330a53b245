# The Argoverse 2 sensor dataset as released: logs, map archives, index, GT, preflight
# (docs/datasets.md section 7); its Feather tables through io/arrow.
flexmap_area(data_av2
  SOURCES
    log_reader.cpp
    map_archive.cpp
    av2_map_gt.cpp
    av2_index.cpp
    av2_gt.cpp
    av2_dataset.cpp
    av2_preflight.cpp
    log_views.cpp
    av2_entry.cpp
  DEPS
    flexmap_data flexmap_io flexmap_geometry flexmap_core opencv_core nlohmann_json::nlohmann_json
)
