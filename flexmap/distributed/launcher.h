#pragma once
// The built-in local launcher: `flexmap_train --nproc N ...` starts N copies of the program on
// this host with the variables torchrun would set (RANK, LOCAL_RANK, WORLD_SIZE,
// LOCAL_WORLD_SIZE, MASTER_ADDR=127.0.0.1, MASTER_PORT, TORCHELASTIC_USE_AGENT_STORE=True):
// like torchrun's agent, the launcher hosts the TCP store itself, on a port the kernel picks, so
// two launches never race for a port. Each copy gets the same arguments without --nproc and
// OMP_NUM_THREADS / OPENBLAS_NUM_THREADS = cores / N unless set.
//
// It forwards SIGINT and SIGTERM to every rank (each finishes its step and the run writes a
// checkpoint), and fails as a whole: when one rank exits with an error or is killed, the others get
// SIGTERM, then SIGKILL after `grace_s`, and the launcher exits with the first failure's code
// (128 + signal for a rank killed by a signal). A rank never outlives the launcher
// (PR_SET_PDEATHSIG).
#include <optional>
#include <string>
#include <vector>

namespace flexmap::dist {

// N from "--nproc N" / "--nproc=N" among the arguments (nullopt without it). Throws
// flexmap::Error (usage) for a value that is not an integer in [1, 1024].
std::optional<int> find_nproc(int argc, char** argv);

// The arguments without --nproc and its value.
std::vector<std::string> without_nproc(int argc, char** argv);

struct LaunchSettings {
  int nproc = 1;
  double grace_s = 30;  // SIGTERM -> SIGKILL for the remaining ranks after a failure
  std::string program;  // "" = /proc/self/exe
};

// Starts the ranks with `args` (args[0] is the name shown) and waits for them; returns the exit
// code described above. Throws flexmap::Error (usage) when already inside a launched run (RANK
// set), (runtime) when the store or a process cannot be started.
int launch_local(const LaunchSettings& options, const std::vector<std::string>& args);

}  // namespace flexmap::dist
