#pragma once
// Child processes for the app tests: start a command through bash with its output in a log, wait
// for it with a timeout, read files, follow a run's checkpoints (tests/apps).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <utility>

#include "support/catch.h"

namespace flexmap::testing {

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Starts `command` through bash (output to `log`); returns its pid.
inline pid_t spawn(const std::string& command, const std::string& log) {
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const std::string line = "exec " + command + " > '" + log + "' 2>&1";
    ::execl("/bin/bash", "bash", "-c", line.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

// Waits for `pid` up to `seconds`; returns its exit code, 128 + signal when a signal ended it,
// or -1 on timeout.
inline int wait_for(pid_t pid, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return -1;
}

// Runs a command to its end; returns {exit code, output}.
inline std::pair<int, std::string> run(const std::string& command, const std::string& log, double timeout = 300) {
  const pid_t pid = spawn(command, log);
  const int code = wait_for(pid, timeout);
  if (code < 0) ::kill(pid, SIGKILL);
  return {code, read_text(log)};
}

// The step `latest` names in the work dir `wd` (-1 when there is none).
inline int64_t latest_step(const std::string& wd) {
  const std::string latest = wd + "/checkpoints/latest";
  if (!std::filesystem::exists(latest)) return -1;
  const std::string name = read_text(latest);
  return std::stoll(name.substr(name.find('_') + 1));
}

// Waits until the run in `wd` has written a checkpoint of at least `step`.
// Waits until `wd` holds a checkpoint at `step` or later; false after `seconds`, or at once when the
// process `run` (which writes them) has ended first. `run` is not reaped: wait_for still sees it.
inline bool wait_for_step(const std::string& wd, int64_t step, double seconds, pid_t run) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (latest_step(wd) >= step) return true;
    siginfo_t info{};
    if (::waitid(P_PID, static_cast<id_t>(run), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == run) {
      return latest_step(wd) >= step;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

}  // namespace flexmap::testing
