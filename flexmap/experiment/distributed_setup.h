#pragma once
// An app's side of a multi-process run (docs/distributed.md): the device of this rank and its
// process group.
#include <memory>
#include <optional>
#include <string>

#include "flexmap/distributed/communicator.h"
#include "flexmap/distributed/environment.h"
#include "flexmap/experiment/experiment_options.h"

namespace flexmap::experiment {

// run.device for this rank: "cuda" becomes "cuda:<LOCAL_RANK>" in a multi-process run (one GPU per
// local rank); "cpu" and an explicit "cuda:N" stay.
std::string rank_device(const std::string& device, const dist::DistEnv& env);

// The process group of `env` (the local communicator for one process), on `device` with the
// `dist` options.
std::shared_ptr<dist::Communicator> connect_ranks(const ExperimentOptions& options, const dist::DistEnv& env,
                                                  const std::string& device);

// For an app's main(): with --nproc N among the arguments, launches N ranks of the app on this host
// (distributed/launcher.h) and returns the launch's exit code; nullopt without --nproc. Errors
// are printed as "<app>: error: ..." and give their exit code.
std::optional<int> launch_if_requested(const std::string& app, int argc, char** argv);

}  // namespace flexmap::experiment
