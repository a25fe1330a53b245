#pragma once
// Logging through spdlog: console (stderr) and, once a run has a work dir, <work_dir>/log.txt.
// Library code logs with spdlog::info/warn/... directly; apps call init_logging once.
#include <string>

#include <spdlog/spdlog.h>

namespace flexmap {

struct LogSettings {
  std::string app_name = "flexmap";
  std::string level = "info";  // trace | debug | info | warn | error
  std::string log_file;        // "" = console only
  std::string tag;             // put in front of every console line, e.g. "rank 1" ("" = none)
};

// Installs the default logger. Safe to call again (e.g. once the work dir is known).
void init_logging(const LogSettings& options);

// Flushes and drops the file sink (before an app exits).
void shutdown_logging();

}  // namespace flexmap
