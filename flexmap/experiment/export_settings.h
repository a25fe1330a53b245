#pragma once
// The export settings an experiment implies: what flexmap_export writes into an export and what
// flexmap_infer assumes of a checkpoint, from one place.
#include "flexmap/deploy/export_model.h"
#include "flexmap/experiment/experiment_options.h"

namespace flexmap::experiment {

// Input size from data.image_size, top_k and classes from eval, bev_range from data.gt, bf16 from
// export; the targets left at their default (one of V = 6, T = 1), config_text and checkpoint
// empty: the caller sets what it knows.
deploy::ExportSettings export_settings(const ExperimentOptions& options);

}  // namespace flexmap::experiment
