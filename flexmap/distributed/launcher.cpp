#include "flexmap/distributed/launcher.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/distributed/store_server.h"

extern char** environ;

namespace flexmap::dist {
namespace {

// The ranks' pids, for the signal handler (async-signal-safe: plain kill()).
constexpr int kMaxRanks = 1024;
pid_t g_children[kMaxRanks];
volatile sig_atomic_t g_num_children = 0;
volatile sig_atomic_t g_forwarded = 0;

void forward_signal(int signal) {
  g_forwarded = signal;
  for (int i = 0; i < g_num_children; ++i) {
    if (g_children[i] > 0) ::kill(g_children[i], signal);
  }
}

int parse_nproc(const std::string& text) {
  if (text.empty() || text.size() > 4 || text.find_first_not_of("0123456789") != std::string::npos) {
    throw usage_error("--nproc " + text + ": expected a number of processes in [1, 1024]");
  }
  const int n = std::stoi(text);
  if (n < 1 || n > kMaxRanks) throw usage_error("--nproc " + text + ": expected a number of processes in [1, 1024]");
  return n;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int s = WTERMSIG(status);
    const char* name = ::strsignal(s);
    return "was killed by signal " + std::to_string(s) + " (" + (name ? name : "?") + ")";
  }
  return "ended with status " + std::to_string(status);
}

int exit_code_of(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace

std::optional<int> find_nproc(int argc, char** argv) {
  std::optional<int> n;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--nproc") {
      if (i + 1 >= argc) throw usage_error("--nproc: missing value");
      n = parse_nproc(argv[++i]);
    } else if (a.rfind("--nproc=", 0) == 0) {
      n = parse_nproc(a.substr(8));
    }
  }
  return n;
}

std::vector<std::string> without_nproc(int argc, char** argv) {
  std::vector<std::string> out;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (i > 0 && a == "--nproc") {
      ++i;
      continue;
    }
    if (i > 0 && a.rfind("--nproc=", 0) == 0) continue;
    out.push_back(a);
  }
  return out;
}

int launch_local(const LaunchSettings& options, const std::vector<std::string>& args) {
  if (std::getenv("RANK") != nullptr || std::getenv("WORLD_SIZE") != nullptr) {
    throw usage_error("--nproc inside a launched run (RANK / WORLD_SIZE are set): use one launcher");
  }
  const int n = options.nproc;
  // The store, hosted here (torchrun's agent store); the ranks are its clients.
  const StoreServer store;
  const int port = store.port();
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const std::string threads = std::to_string(std::max(1u, cores / static_cast<unsigned>(n)));
  const std::string program = options.program.empty() ? "/proc/self/exe" : options.program;

  // Everything a child needs is built before fork: the child only calls async-signal-safe code.
  std::vector<std::vector<std::string>> envs(static_cast<size_t>(n));
  for (int r = 0; r < n; ++r) {
    auto& env = envs[static_cast<size_t>(r)];
    const char* drop[] = {"RANK=",
                          "LOCAL_RANK=",
                          "WORLD_SIZE=",
                          "LOCAL_WORLD_SIZE=",
                          "MASTER_ADDR=",
                          "MASTER_PORT=",
                          "TORCHELASTIC_USE_AGENT_STORE=",
                          "TORCHELASTIC_RESTART_COUNT="};
    for (char** e = environ; *e != nullptr; ++e) {
      bool keep = true;
      for (const char* d : drop) keep = keep && std::strncmp(*e, d, std::strlen(d)) != 0;
      if (keep) env.emplace_back(*e);
    }
    env.push_back("RANK=" + std::to_string(r));
    env.push_back("LOCAL_RANK=" + std::to_string(r));
    env.push_back("WORLD_SIZE=" + std::to_string(n));
    env.push_back("LOCAL_WORLD_SIZE=" + std::to_string(n));
    env.push_back("MASTER_ADDR=127.0.0.1");
    env.push_back("MASTER_PORT=" + std::to_string(port));
    env.push_back("TORCHELASTIC_USE_AGENT_STORE=True");
    env.push_back("TORCHELASTIC_RESTART_COUNT=0");
    if (std::getenv("OMP_NUM_THREADS") == nullptr) env.push_back("OMP_NUM_THREADS=" + threads);
    if (std::getenv("OPENBLAS_NUM_THREADS") == nullptr) env.push_back("OPENBLAS_NUM_THREADS=" + threads);
  }
  auto pointers = [](std::vector<std::string>& strings) {
    std::vector<char*> p;
    for (auto& s : strings) p.push_back(s.data());
    p.push_back(nullptr);
    return p;
  };
  std::vector<std::string> argv_copy = args;
  auto child_argv = pointers(argv_copy);
  std::vector<std::vector<char*>> child_envs;
  for (auto& e : envs) child_envs.push_back(pointers(e));

  struct sigaction action;
  std::memset(&action, 0, sizeof(action));
  action.sa_handler = forward_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  struct sigaction old_int, old_term;
  sigaction(SIGINT, &action, &old_int);
  sigaction(SIGTERM, &action, &old_term);

  const pid_t launcher = ::getpid();
  spdlog::info("--nproc {}: starting {} ranks (store 127.0.0.1:{}, {} threads each)", n, n, port, threads);
  // SIGINT / SIGTERM are blocked around each fork: a child must never run the forwarding handler
  // (it would swallow the signal meant for it); it resets them to the default before unblocking.
  sigset_t stop_signals, previous;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  for (int r = 0; r < n; ++r) {
    sigprocmask(SIG_BLOCK, &stop_signals, &previous);
    const pid_t pid = ::fork();
    if (pid < 0) {
      sigprocmask(SIG_SETMASK, &previous, nullptr);
      forward_signal(SIGKILL);
      throw runtime_error("--nproc", std::string("fork failed: ") + std::strerror(errno));
    }
    if (pid == 0) {
      // Its own process group: a Ctrl-C on the terminal reaches the launcher alone, which forwards
      // it once (a second SIGINT would mean "stop at once").
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != launcher) ::_exit(1);  // the launcher died before prctl
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      sigprocmask(SIG_SETMASK, &previous, nullptr);  // a pending SIGTERM ends the child now
      ::execve(program.c_str(), child_argv.data(), child_envs[static_cast<size_t>(r)].data());
      static const char kFailed[] = "flexmap: --nproc: exec failed\n";
      const ssize_t w = ::write(STDERR_FILENO, kFailed, sizeof(kFailed) - 1);
      (void)w;
      ::_exit(127);
    }
    g_children[r] = pid;
    g_num_children = r + 1;
    sigprocmask(SIG_SETMASK, &previous, nullptr);
  }

  // Waits for the ranks; the first failure stops the others.
  int remaining = n, first_failure = -1, code = 0;
  std::chrono::steady_clock::time_point kill_at{};
  bool terminating = false;
  while (remaining > 0) {
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, terminating ? WNOHANG : 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (pid == 0) {
      if (std::chrono::steady_clock::now() >= kill_at) {
        spdlog::error("--nproc: {} rank(s) still running {:.0f} s after SIGTERM: SIGKILL", remaining, options.grace_s);
        forward_signal(SIGKILL);
        kill_at = std::chrono::steady_clock::time_point::max();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    int rank = -1;
    for (int r = 0; r < n; ++r) {
      if (g_children[r] == pid) rank = r;
    }
    if (rank < 0) continue;
    g_children[rank] = -1;
    --remaining;
    const bool failed = !(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    if (failed && first_failure < 0) {
      first_failure = rank;
      code = exit_code_of(status);
      if (g_forwarded == 0) {
        spdlog::error("--nproc: rank {} (pid {}) {}: stopping the other {} rank(s)", rank, pid, describe_status(status),
                      remaining);
      }
      if (remaining > 0 && !terminating) {
        terminating = true;
        kill_at =
            std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int64_t>(options.grace_s * 1000));
        for (int r = 0; r < n; ++r) {
          if (g_children[r] > 0) ::kill(g_children[r], SIGTERM);
        }
      }
    }
  }
  g_num_children = 0;
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  return first_failure < 0 ? 0 : code;
}

}  // namespace flexmap::dist
