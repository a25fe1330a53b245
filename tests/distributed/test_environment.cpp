#include <map>
#include <string>

#include "flexmap/core/error.h"
#include "flexmap/distributed/environment.h"
#include "support/catch.h"

using namespace flexmap::dist;

namespace {

DistEnv read(const std::map<std::string, std::string>& vars) {
  return read_dist_env([&](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  });
}

std::string error_of(const std::map<std::string, std::string>& vars) {
  try {
    read(vars);
  } catch (const flexmap::Error& e) {
    CHECK(e.exit_code() == 2);
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("no launcher: one process", "[distributed][env]") {
  const auto e = read({});
  CHECK(e.world_size == 1);
  CHECK(e.rank == 0);
  CHECK_FALSE(e.distributed());
  CHECK(e.launcher == "none");
}

TEST_CASE("torchrun's variables, with and without the agent store", "[distributed][env]") {
  const std::map<std::string, std::string> torchrun = {
      {"RANK", "5"},
      {"WORLD_SIZE", "16"},
      {"LOCAL_RANK", "1"},
      {"LOCAL_WORLD_SIZE", "8"},
      {"MASTER_ADDR", "node-a"},
      {"MASTER_PORT", "29400"},
  };
  auto e = read(torchrun);
  CHECK(e.launcher == "torchrun");
  CHECK(e.rank == 5);
  CHECK(e.world_size == 16);
  CHECK(e.local_rank == 1);
  CHECK(e.local_world_size == 8);
  CHECK(e.master_addr == "node-a");
  CHECK(e.master_port == 29400);
  CHECK_FALSE(e.agent_store);
  CHECK(e.describe() == "rank 5/16 (local 1/8)");
  auto agent = torchrun;
  agent["TORCHELASTIC_USE_AGENT_STORE"] = "True";
  agent["TORCHELASTIC_RESTART_COUNT"] = "2";
  e = read(agent);
  CHECK(e.agent_store);
  CHECK(e.store_prefix == "/worker/attempt_2");
  // torchrun inside an sbatch script: torchrun's variables win.
  auto both = torchrun;
  both["SLURM_PROCID"] = "0";
  both["SLURM_NTASKS"] = "2";
  CHECK(read(both).rank == 5);
  // One process under torchrun needs no address.
  CHECK(read({{"RANK", "0"}, {"WORLD_SIZE", "1"}}).world_size == 1);
}

TEST_CASE("SLURM's variables", "[distributed][env]") {
  const std::map<std::string, std::string> slurm = {
      {"SLURM_PROCID", "9"},
      {"SLURM_NTASKS", "12"},
      {"SLURM_LOCALID", "1"},
      {"SLURM_NODEID", "2"},
      {"SLURM_STEP_TASKS_PER_NODE", "4(x2),4"},
      {"SLURM_STEP_NODELIST", "gpu[07-09]"},
  };
  auto e = read(slurm);
  CHECK(e.launcher == "slurm");
  CHECK(e.rank == 9);
  CHECK(e.world_size == 12);
  CHECK(e.local_rank == 1);
  CHECK(e.local_world_size == 4);
  CHECK(e.master_addr == "gpu07");
  CHECK(e.master_port == 29500);
  auto set = slurm;
  set["MASTER_ADDR"] = "10.0.0.5";
  set["MASTER_PORT"] = "12345";
  e = read(set);
  CHECK(e.master_addr == "10.0.0.5");
  CHECK(e.master_port == 12345);
  CHECK(expand_slurm_nodelist("gpu[01-03,07],cpu5") ==
        std::vector<std::string>{"gpu01", "gpu02", "gpu03", "gpu07", "cpu5"});
  CHECK(expand_slurm_nodelist("node9") == std::vector<std::string>{"node9"});
  CHECK(expand_slurm_nodelist("n[8-10]") == std::vector<std::string>{"n8", "n9", "n10"});
  CHECK(expand_slurm_tasks_per_node("2(x3),1") == std::vector<int>{2, 2, 2, 1});
}

TEST_CASE("bad launcher variables are usage errors naming the variable", "[distributed][env]") {
  CHECK(error_of({{"RANK", "1"}}) == "WORLD_SIZE is not set, but RANK is");
  CHECK(error_of({{"WORLD_SIZE", "2"}}) == "RANK is not set, but WORLD_SIZE is");
  CHECK(error_of({{"RANK", "x"}, {"WORLD_SIZE", "2"}}) == "RANK='x': not a number");
  CHECK(error_of({{"RANK", "2"}, {"WORLD_SIZE", "2"}}) == "RANK=2 is outside [0, WORLD_SIZE=2)");
  CHECK(error_of({{"RANK", "0"}, {"WORLD_SIZE", "0"}}) == "WORLD_SIZE=0: must be >= 1");
  CHECK(error_of({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"LOCAL_WORLD_SIZE", "3"}}) ==
        "LOCAL_WORLD_SIZE=3 must lie in [1, WORLD_SIZE=2]");
  CHECK(error_of({{"RANK", "0"}, {"WORLD_SIZE", "2"}}) == "MASTER_ADDR is not set, but WORLD_SIZE=2 is");
  CHECK(error_of({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "70000"}}) ==
        "MASTER_PORT=70000: not a TCP port");
  CHECK(error_of({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "99999999999"}}) ==
        "MASTER_PORT='99999999999': not a number");
  CHECK(error_of({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "2"}}) ==
        "SLURM_NTASKS > 1 but neither MASTER_ADDR nor SLURM_STEP_NODELIST is set");
  CHECK_THAT(error_of({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "2"}, {"SLURM_STEP_NODELIST", "gpu[01-"}}),
             Catch::Contains("SLURM node list 'gpu[01-': unclosed '['"));
  CHECK_THAT(error_of({{"SLURM_PROCID", "0"},
                       {"SLURM_NTASKS", "2"},
                       {"SLURM_NODEID", "3"},
                       {"SLURM_TASKS_PER_NODE", "1(x2)"},
                       {"MASTER_ADDR", "h"}}),
             Catch::Contains("SLURM_NODEID=3 is outside the 2 nodes"));
}
