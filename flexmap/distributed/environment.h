#pragma once
// Where a process stands in a multi-process run, read from the launcher's environment:
//   torchrun (and flexmap_train --nproc): RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE,
//     MASTER_ADDR, MASTER_PORT; with TORCHELASTIC_USE_AGENT_STORE=True the launcher hosts the TCP
//     store and every rank is a client under the prefix /worker/attempt_<TORCHELASTIC_RESTART_COUNT>;
//   SLURM (srun): SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID, SLURM_STEP_TASKS_PER_NODE (or
//     SLURM_TASKS_PER_NODE), the first host of SLURM_STEP_NODELIST / SLURM_JOB_NODELIST unless
//     MASTER_ADDR is set, MASTER_PORT or 29500.
// torchrun's variables win when both are present (torchrun inside an sbatch script). Neither: one
// process (world size 1).
#include <functional>
#include <string>
#include <vector>

namespace flexmap::dist {

struct DistEnv {
  int rank = 0, world_size = 1;
  int local_rank = 0, local_world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  // The TCP store is hosted by the launcher (torchrun's agent, flexmap_train --nproc): every rank
  // connects as a client and keys live under store_prefix.
  bool agent_store = false;
  std::string store_prefix;
  std::string launcher = "none";  // "torchrun", "slurm" or "none"

  bool distributed() const { return world_size > 1; }
  // "rank 1/8 (local 1/8)"
  std::string describe() const;
};

// Reads the variables through `get` (nullptr when unset; std::getenv by default). Throws
// flexmap::Error (usage, exit 2) naming the variable for a value that is not a number, a rank
// outside [0, world size) or a missing partner variable (RANK without WORLD_SIZE, ...).
DistEnv read_dist_env(const std::function<const char*(const char*)>& get = {});

// The hosts of a SLURM node list, in order: "gpu[01-03,07],cpu5" -> gpu01, gpu02, gpu03, gpu07,
// cpu5 (zero padding kept). Throws flexmap::Error (usage) on a malformed list.
std::vector<std::string> expand_slurm_nodelist(const std::string& list);

// Tasks per node from SLURM's "2(x3),1" form: {2, 2, 2, 1}.
std::vector<int> expand_slurm_tasks_per_node(const std::string& spec);

}  // namespace flexmap::dist
