#include "flexmap/experiment/experiment_config.h"

#include "flexmap/core/config_reader.h"
#include "flexmap/core/error.h"
#include "flexmap/core/text.h"
#include "flexmap/data/registry/dataset_registry.h"

namespace flexmap::experiment {

ExperimentConfig load_experiment_config(const std::string& file, const std::vector<std::string>& overrides) {
  ExperimentConfig result{ExperimentOptions{}, config::ConfigTree::load_file(file)};
  result.tree.apply_overrides(overrides);
  result.options = config::read_options<ExperimentOptions>(result.tree);
  // data.dataset against the registry (an options header cannot include it), named as the
  // reader names its own errors: the file or --set that set the key.
  const std::string& dataset = result.options.data().dataset();
  if (data::find_dataset(dataset) == nullptr) {
    throw config_error(result.tree.source_of("data.dataset"), "data.dataset",
                       "must be one of " + join(data::dataset_names()) + " (got '" + dataset + "')");
  }
  return result;
}

std::string resolved_config_yaml(const ExperimentOptions& options) {
  return "# resolved FlexMap config: every option, defaults included\n" + config::to_yaml(options);
}

std::string resolve_work_dir(const ExperimentOptions& options, const std::optional<std::string>& cli_work_dir) {
  if (cli_work_dir) return *cli_work_dir;
  if (!options.run().work_dir().empty()) return options.run().work_dir();
  return "work_dirs/" + options.run().name();
}

}  // namespace flexmap::experiment
