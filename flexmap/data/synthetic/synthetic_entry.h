#pragma once
// The synthetic world's registry entry (data.dataset: synthetic): made on the fly, nothing to
// prepare.
#include "flexmap/data/dataset_entry.h"

namespace flexmap::data::synthetic {

DatasetEntry dataset_entry();

}  // namespace flexmap::data::synthetic
