#include "flexmap/experiment/app.h"

#include <cstdio>
#include <filesystem>
#include <thread>

#include <c10/util/Exception.h>
#include <torch/torch.h>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"
#include "flexmap/core/logging.h"
#include "flexmap/core/text.h"
#include "flexmap/core/threading/runtime_env.h"

namespace flexmap::experiment {

namespace {

void set_intra_op_threads(int64_t n) {
  // libtorch's default counts physical cores (1 on a 2-vCPU machine).
  if (at::get_num_threads() != n) torch::set_num_threads(static_cast<int>(n));
}

void print_error(const std::string& app, const std::string& message) {
  shutdown_logging();
  std::fprintf(stderr, "%s: error: %s\n", app.c_str(), message.c_str());
  std::fflush(stderr);
}

// The console level of a rank other than 0: its warnings and errors only.
std::string rank_log_level(const dist::DistEnv& env, const std::string& level) {
  if (env.rank == 0 || level == "error") return level;
  return "warn";
}

int run_app_unguarded(const AppSpec& spec, int argc, char** argv, const std::function<int(AppContext&)>& body) {
  const dist::DistEnv env = dist::read_dist_env();
  const std::string tag = env.distributed() ? "rank " + std::to_string(env.rank) : "";
  init_logging({spec.name, rank_log_level(env, "info"), "", tag});
  // Every core (a local rank's share of them) until the config says otherwise.
  const int64_t cores = std::max<int64_t>(1, std::thread::hardware_concurrency() / env.local_world_size);
  set_intra_op_threads(cores);
  AppContext ctx{spec, CommandLine::parse(spec, argc, argv), std::nullopt, "", env};
  if (ctx.cli.help_requested()) {
    std::fputs(CommandLine::help_text(spec).c_str(), stdout);
    return 0;
  }
  if (spec.uses_config) {
    ctx.config = load_experiment_config(ctx.cli.config_file(), ctx.cli.overrides());
    const auto& run = ctx.config->options.run();
    ctx.work_dir = resolve_work_dir(ctx.config->options, ctx.cli.work_dir());
    std::error_code ec;
    std::filesystem::create_directories(ctx.work_dir, ec);
    if (ec) throw runtime_error(ctx.work_dir, "cannot create work dir: " + ec.message());
    const bool main_process = env.rank == 0;
    init_logging({spec.name, rank_log_level(env, run.log_level()), main_process ? ctx.work_dir + "/log.txt" : "", tag});
    const std::string resolved = ctx.work_dir + "/config.yaml";
    if (main_process) write_file_atomic(resolved, resolved_config_yaml(ctx.config->options));
    spdlog::info("{}: config {} is valid; resolved config written to {}", spec.name, ctx.cli.config_file(), resolved);
    set_intra_op_threads(run.num_threads() > 0 ? run.num_threads() : cores);
    if (ctx.cli.check_config_only()) return 0;
  }
  return body(ctx);
}

}  // namespace

int run_app(const AppSpec& spec, int argc, char** argv, const std::function<int(AppContext&)>& body) {
  threading::apply_runtime_env(argc, argv);  // restarts once when OpenMP / OpenBLAS settings are missing
  try {
    const int code = run_app_unguarded(spec, argc, argv, body);
    shutdown_logging();
    return code;
  } catch (const Error& e) {
    print_error(spec.name, e.what());
    return e.exit_code();
  } catch (const c10::Error& e) {
    print_error(spec.name, "libtorch: " + first_line(e.what_without_backtrace()));
    return 1;
  } catch (const std::exception& e) {
    print_error(spec.name, e.what());
    return 1;
  }
}

}  // namespace flexmap::experiment
