#include "flexmap/core/logging.h"

#include <filesystem>
#include <vector>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include "flexmap/core/error.h"

namespace flexmap {

void init_logging(const LogSettings& options) {
  std::vector<spdlog::sink_ptr> sinks;
  auto console = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  console->set_pattern(options.tag.empty() ? std::string("%^[%H:%M:%S %l]%$ %v")
                                           : "%^[%H:%M:%S %l " + options.tag + "]%$ %v");
  sinks.push_back(console);
  if (!options.log_file.empty()) {
    std::error_code ec;
    const std::filesystem::path file(options.log_file);
    if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
    try {
      auto file_sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(options.log_file, /*truncate=*/false);
      file_sink->set_pattern("[%Y-%m-%d %H:%M:%S.%e %l] %v");
      sinks.push_back(file_sink);
    } catch (const spdlog::spdlog_ex& e) {
      throw runtime_error(options.log_file, std::string("cannot open log file: ") + e.what());
    }
  }
  auto logger = std::make_shared<spdlog::logger>(options.app_name, sinks.begin(), sinks.end());
  const auto level = spdlog::level::from_str(options.level);
  logger->set_level(level);
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(logger);
  spdlog::flush_every(std::chrono::seconds(2));
}

void shutdown_logging() {
  if (auto logger = spdlog::default_logger()) logger->flush();
}

}  // namespace flexmap
