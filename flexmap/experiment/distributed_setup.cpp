#include "flexmap/experiment/distributed_setup.h"

#include <cstdio>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/distributed/launcher.h"

namespace flexmap::experiment {

std::string rank_device(const std::string& device, const dist::DistEnv& env) {
  if (device == "cuda" && env.distributed()) return "cuda:" + std::to_string(env.local_rank);
  return device;
}

std::shared_ptr<dist::Communicator> connect_ranks(const ExperimentOptions& options, const dist::DistEnv& env,
                                                  const std::string& device) {
  if (!env.distributed()) return dist::Communicator::local();
  spdlog::info("distributed: {} of {} processes ({}), store {}:{}{}, device {}", env.describe(), env.world_size,
               env.launcher, env.master_addr, env.master_port, env.agent_store ? " (the launcher's)" : "", device);
  return dist::Communicator::connect(env, options.dist(), torch::Device(device));
}

std::optional<int> launch_if_requested(const std::string& app, int argc, char** argv) {
  try {
    const auto n = dist::find_nproc(argc, argv);
    if (!n) return std::nullopt;
    dist::LaunchSettings lo;
    lo.nproc = *n;
    return dist::launch_local(lo, dist::without_nproc(argc, argv));
  } catch (const Error& e) {
    std::fprintf(stderr, "%s: error: %s\n", app.c_str(), e.what());
    return e.exit_code();
  }
}

}  // namespace flexmap::experiment
