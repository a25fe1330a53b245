#pragma once
// The shared main() of every app: parses the command line, loads and validates the config, sets up
// the work dir (resolved config.yaml, log.txt), then runs the app body. Every flexmap::Error is
// caught here and printed as one line "<app>: error: <message>"; the exit code is 2 for usage and
// config errors and 1 for runtime failures.
//
// In a multi-process run (torchrun, SLURM, flexmap_train --nproc: distributed/environment.h) rank
// 0 writes config.yaml and log.txt; the other ranks log warnings and errors only, to the console,
// tagged "rank N", and `run.num_threads: 0` gives each of the local ranks its share of the cores.
#include <functional>
#include <optional>
#include <string>

#include "flexmap/core/command_line.h"
#include "flexmap/distributed/environment.h"
#include "flexmap/experiment/experiment_config.h"

namespace flexmap::experiment {

struct AppContext {
  const AppSpec& spec;
  CommandLine cli;
  std::optional<ExperimentConfig> config;  // set when spec.uses_config
  std::string work_dir;                    // created; holds config.yaml and log.txt
  dist::DistEnv dist;                      // this process's place in a multi-process run
};

int run_app(const AppSpec& spec, int argc, char** argv, const std::function<int(AppContext&)>& body);

}  // namespace flexmap::experiment
