#pragma once
// Argoverse 2's registry entry (data.dataset: av2): the reader, and flexmap_prepare's preflight,
// GT caches and image paths.
#include "flexmap/data/dataset_entry.h"

namespace flexmap::data::av2 {

DatasetEntry dataset_entry();

}  // namespace flexmap::data::av2
