#pragma once
// Loading an experiment: config file + `_base_` chain + `--set` overrides -> validated
// ExperimentOptions, plus the resolved config (every field, defaults included) as YAML text.
#include <optional>
#include <string>
#include <vector>

#include "flexmap/core/config_tree.h"
#include "flexmap/experiment/experiment_options.h"

namespace flexmap::experiment {

struct ExperimentConfig {
  ExperimentOptions options;
  config::ConfigTree tree;
};

// Throws flexmap::Error (kConfig) naming the file / override and the key path.
ExperimentConfig load_experiment_config(const std::string& file, const std::vector<std::string>& overrides = {});

// The fully resolved config as YAML (what <work_dir>/config.yaml holds). Loading it back gives the
// same options.
std::string resolved_config_yaml(const ExperimentOptions& options);

// --work-dir, else run.work_dir, else work_dirs/<run.name>.
std::string resolve_work_dir(const ExperimentOptions& options, const std::optional<std::string>& cli_work_dir);

}  // namespace flexmap::experiment
