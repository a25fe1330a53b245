#include "flexmap/distributed/environment.h"

#include <cstdlib>
#include <optional>

#include "flexmap/core/error.h"

namespace flexmap::dist {
namespace {

using Getter = std::function<const char*(const char*)>;

std::optional<std::string> read(const Getter& get, const char* name) {
  const char* v = get(name);
  if (v == nullptr || *v == '\0') return std::nullopt;
  return std::string(v);
}

// A non-negative decimal integer below 2^31, or a usage error naming the variable.
int parse_int(const std::string& text, const char* name) {
  if (text.empty() || text.size() > 10) throw usage_error(std::string(name) + "='" + text + "': not a number");
  long long v = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') throw usage_error(std::string(name) + "='" + text + "': not a number");
    v = v * 10 + (c - '0');
  }
  if (v > 0x7fffffffLL) throw usage_error(std::string(name) + "='" + text + "': out of range");
  return static_cast<int>(v);
}

std::optional<int> read_int(const Getter& get, const char* name) {
  const auto v = read(get, name);
  if (!v) return std::nullopt;
  return parse_int(*v, name);
}

int required_int(const Getter& get, const char* name, const char* because) {
  const auto v = read_int(get, name);
  if (!v) throw usage_error(std::string(name) + " is not set, but " + because + " is");
  return *v;
}

void check_layout(const DistEnv& e, const char* rank_name, const char* world_name, const char* local_name,
                  const char* local_world_name) {
  if (e.world_size < 1)
    throw usage_error(std::string(world_name) + "=" + std::to_string(e.world_size) + ": must be >= 1");
  if (e.rank >= e.world_size) {
    throw usage_error(std::string(rank_name) + "=" + std::to_string(e.rank) + " is outside [0, " + world_name + "=" +
                      std::to_string(e.world_size) + ")");
  }
  if (e.local_world_size < 1 || e.local_world_size > e.world_size) {
    throw usage_error(std::string(local_world_name) + "=" + std::to_string(e.local_world_size) + " must lie in [1, " +
                      world_name + "=" + std::to_string(e.world_size) + "]");
  }
  if (e.local_rank >= e.local_world_size) {
    throw usage_error(std::string(local_name) + "=" + std::to_string(e.local_rank) + " is outside [0, " +
                      local_world_name + "=" + std::to_string(e.local_world_size) + ")");
  }
}

int read_port(const Getter& get, int fallback) {
  const auto port = read_int(get, "MASTER_PORT");
  if (!port) return fallback;
  if (*port < 1 || *port > 65535) throw usage_error("MASTER_PORT=" + std::to_string(*port) + ": not a TCP port");
  return *port;
}

}  // namespace

std::string DistEnv::describe() const {
  return "rank " + std::to_string(rank) + "/" + std::to_string(world_size) + " (local " + std::to_string(local_rank) +
         "/" + std::to_string(local_world_size) + ")";
}

std::vector<std::string> expand_slurm_nodelist(const std::string& list) {
  std::vector<std::string> hosts;
  auto bad = [&](const std::string& why) { return usage_error("SLURM node list '" + list + "': " + why); };
  size_t i = 0;
  while (i < list.size()) {
    // One entry: a prefix, then optionally [ranges], up to the next top-level comma.
    size_t j = i;
    while (j < list.size() && list[j] != ',' && list[j] != '[') ++j;
    const std::string prefix = list.substr(i, j - i);
    if (j < list.size() && list[j] == '[') {
      const size_t close = list.find(']', j);
      if (close == std::string::npos) throw bad("unclosed '['");
      if (prefix.empty()) throw bad("a range without a host name");
      const std::string ranges = list.substr(j + 1, close - j - 1);
      size_t k = 0;
      while (k <= ranges.size()) {
        size_t end = ranges.find(',', k);
        if (end == std::string::npos) end = ranges.size();
        const std::string r = ranges.substr(k, end - k);
        const size_t dash = r.find('-');
        const std::string lo = r.substr(0, dash), hi = dash == std::string::npos ? lo : r.substr(dash + 1);
        if (lo.empty() || hi.empty() || lo.size() > 9 || hi.size() > 9) throw bad("bad range '" + r + "'");
        for (const char c : lo + hi) {
          if (c < '0' || c > '9') throw bad("bad range '" + r + "'");
        }
        const long a = std::stol(lo), b = std::stol(hi);
        if (b < a || b - a > 100000) throw bad("bad range '" + r + "'");
        for (long n = a; n <= b; ++n) {
          std::string digits = std::to_string(n);
          if (digits.size() < lo.size()) digits.insert(0, lo.size() - digits.size(), '0');  // zero padding
          hosts.push_back(prefix + digits);
        }
        k = end + 1;
      }
      j = close + 1;
      // A suffix after the brackets is not part of SLURM's short form used here.
      if (j < list.size() && list[j] != ',') throw bad("text after ']'");
    } else {
      if (prefix.empty()) throw bad("an empty host name");
      hosts.push_back(prefix);
    }
    i = j + 1;
  }
  if (hosts.empty()) throw bad("no host");
  return hosts;
}

std::vector<int> expand_slurm_tasks_per_node(const std::string& spec) {
  std::vector<int> out;
  size_t i = 0;
  while (i < spec.size()) {
    size_t end = spec.find(',', i);
    if (end == std::string::npos) end = spec.size();
    const std::string item = spec.substr(i, end - i);
    const size_t paren = item.find("(x");
    const int tasks = parse_int(item.substr(0, paren), "SLURM_TASKS_PER_NODE");
    int repeat = 1;
    if (paren != std::string::npos) {
      if (item.back() != ')') throw usage_error("SLURM_TASKS_PER_NODE='" + spec + "': malformed");
      repeat = parse_int(item.substr(paren + 2, item.size() - paren - 3), "SLURM_TASKS_PER_NODE");
    }
    if (repeat > 100000) throw usage_error("SLURM_TASKS_PER_NODE='" + spec + "': malformed");
    out.insert(out.end(), static_cast<size_t>(repeat), tasks);
    i = end + 1;
  }
  if (out.empty()) throw usage_error("SLURM_TASKS_PER_NODE='" + spec + "': empty");
  return out;
}

DistEnv read_dist_env(const std::function<const char*(const char*)>& getter) {
  const Getter get = getter ? getter : Getter([](const char* name) { return std::getenv(name); });
  DistEnv e;
  if (read(get, "RANK") || read(get, "WORLD_SIZE")) {
    // torchrun, flexmap_train --nproc, or a hand-made launch.
    e.launcher = "torchrun";
    e.rank = required_int(get, "RANK", "WORLD_SIZE");
    e.world_size = required_int(get, "WORLD_SIZE", "RANK");
    e.local_rank = read_int(get, "LOCAL_RANK").value_or(e.rank);
    e.local_world_size = read_int(get, "LOCAL_WORLD_SIZE").value_or(e.world_size);
    check_layout(e, "RANK", "WORLD_SIZE", "LOCAL_RANK", "LOCAL_WORLD_SIZE");
    if (e.world_size > 1) {
      const auto addr = read(get, "MASTER_ADDR");
      if (!addr) throw usage_error("MASTER_ADDR is not set, but WORLD_SIZE=" + std::to_string(e.world_size) + " is");
      e.master_addr = *addr;
      if (!read(get, "MASTER_PORT")) {
        throw usage_error("MASTER_PORT is not set, but WORLD_SIZE=" + std::to_string(e.world_size) + " is");
      }
      e.master_port = read_port(get, 29500);
    }
    const auto agent = read(get, "TORCHELASTIC_USE_AGENT_STORE");
    e.agent_store = agent && (*agent == "True" || *agent == "true" || *agent == "1");
    if (e.agent_store) {
      e.store_prefix = "/worker/attempt_" + std::to_string(read_int(get, "TORCHELASTIC_RESTART_COUNT").value_or(0));
    }
    return e;
  }
  if (read(get, "SLURM_PROCID") && read(get, "SLURM_NTASKS")) {
    e.launcher = "slurm";
    e.rank = required_int(get, "SLURM_PROCID", "SLURM_NTASKS");
    e.world_size = required_int(get, "SLURM_NTASKS", "SLURM_PROCID");
    e.local_rank = read_int(get, "SLURM_LOCALID").value_or(0);
    const auto per_node = read(get, "SLURM_STEP_TASKS_PER_NODE") ? read(get, "SLURM_STEP_TASKS_PER_NODE")
                                                                 : read(get, "SLURM_TASKS_PER_NODE");
    e.local_world_size = e.world_size;
    if (per_node) {
      const auto tasks = expand_slurm_tasks_per_node(*per_node);
      const int node = read_int(get, "SLURM_NODEID").value_or(0);
      if (node >= static_cast<int>(tasks.size())) {
        throw usage_error("SLURM_NODEID=" + std::to_string(node) + " is outside the " + std::to_string(tasks.size()) +
                          " nodes of SLURM_TASKS_PER_NODE='" + *per_node + "'");
      }
      e.local_world_size = tasks[static_cast<size_t>(node)];
    }
    check_layout(e, "SLURM_PROCID", "SLURM_NTASKS", "SLURM_LOCALID", "SLURM_TASKS_PER_NODE");
    if (const auto addr = read(get, "MASTER_ADDR")) {
      e.master_addr = *addr;
    } else if (e.world_size > 1) {
      auto list = read(get, "SLURM_STEP_NODELIST");
      if (!list) list = read(get, "SLURM_JOB_NODELIST");
      if (!list) throw usage_error("SLURM_NTASKS > 1 but neither MASTER_ADDR nor SLURM_STEP_NODELIST is set");
      e.master_addr = expand_slurm_nodelist(*list).front();
    }
    e.master_port = read_port(get, 29500);
    return e;
  }
  return e;
}

}  // namespace flexmap::dist
