#include "flexmap/core/progress.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include <spdlog/spdlog.h>

namespace flexmap {

namespace {

double steady_seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

std::string format_rate(double rate, const std::string& unit) {
  char buf[64];
  if (rate >= 1.0 || rate == 0.0) {
    std::snprintf(buf, sizeof buf, "%.2f %s/s", rate, unit.c_str());
  } else {
    std::snprintf(buf, sizeof buf, "%.2f s/%s", 1.0 / rate, unit.c_str());
  }
  return buf;
}

}  // namespace

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto total = static_cast<long long>(std::llround(seconds));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", total / 3600, (total / 60) % 60, total % 60);
  return buf;
}

Progress::Progress(std::string label, int64_t total, ProgressSettings options)
    : label_(std::move(label)), total_(total), options_(std::move(options)), clock_(steady_seconds) {
  using Mode = ProgressSettings::Mode;
  bar_mode_ = options_.mode == Mode::kBar || (options_.mode == Mode::kAuto && ::isatty(STDERR_FILENO) == 1);
  start_ = last_emit_ = clock_();
  sink_ = [](const std::string& line, bool is_bar) {
    if (is_bar) {
      std::fprintf(stderr, "\r%s\033[K", line.c_str());
      std::fflush(stderr);
    } else {
      spdlog::info("{}", line);
    }
  };
}

Progress::~Progress() {
  if (!finished_) finish();
}

void Progress::set_clock(Clock clock) {
  clock_ = std::move(clock);
  start_ = last_emit_ = clock_();
}

void Progress::advance(int64_t n) { set_done(done_ + n); }

void Progress::set_done(int64_t done) {
  done_ = done;
  maybe_emit(false);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  // The final state goes to the log (and so to log.txt) in both modes; a bar is cleared first.
  if (bar_mode_) sink_("", true);
  sink_(render(false), false);
}

void Progress::maybe_emit(bool force) {
  const double now = clock_();
  const double interval = bar_mode_ ? options_.redraw_interval_s : options_.log_interval_s;
  if (!force && now - last_emit_ < interval) return;
  last_emit_ = now;
  sink_(render(bar_mode_), bar_mode_);
}

std::string Progress::render(bool with_bar) const {
  const double elapsed = clock_() - start_;
  const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0;
  std::string line = label_;
  char buf[128];
  if (total_ > 0) {
    const double frac = std::min(1.0, static_cast<double>(done_) / static_cast<double>(total_));
    if (with_bar) {
      const int filled = static_cast<int>(frac * options_.bar_width);
      std::string bar(static_cast<size_t>(options_.bar_width), ' ');
      for (int i = 0; i < filled; ++i) bar[static_cast<size_t>(i)] = '=';
      if (filled < options_.bar_width) bar[static_cast<size_t>(filled)] = '>';
      line += " [" + bar + "]";
    }
    std::snprintf(buf, sizeof buf, " %lld/%lld %3.0f%%", static_cast<long long>(done_), static_cast<long long>(total_),
                  100.0 * frac);
    line += buf;
  } else {
    std::snprintf(buf, sizeof buf, " %lld", static_cast<long long>(done_));
    line += buf;
  }
  line += " " + format_rate(rate, options_.unit);
  if (total_ > 0) {
    const double remaining = rate > 0 ? static_cast<double>(total_ - done_) / rate : -1.0;
    line += (done_ >= total_ ? " elapsed " + format_duration(elapsed) : " ETA " + format_duration(remaining));
  } else {
    line += " elapsed " + format_duration(elapsed);
  }
  if (!postfix_.empty()) line += " " + postfix_;
  return line;
}

}  // namespace flexmap
