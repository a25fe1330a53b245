#pragma once
// nuScenes' registry entry (data.dataset: nuscenes): the reader, and flexmap_prepare's preflight,
// GT caches and image paths.
#include "flexmap/data/dataset_entry.h"

namespace flexmap::data::nuscenes {

DatasetEntry dataset_entry();

}  // namespace flexmap::data::nuscenes
