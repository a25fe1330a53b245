# The datasets by name: `data.dataset` -> the dataset (docs/design.md section 5).
flexmap_area(data_registry
  SOURCES
    dataset_registry.cpp
    dataset_factory.cpp
  DEPS
    flexmap_data_synthetic flexmap_data_nuscenes flexmap_data_av2 flexmap_data
)
