#pragma once
// Progress of long loops (training steps, evaluation frames, rendering): a bar with rate and ETA
// when stderr is a terminal, otherwise one log line every `log_interval_s` seconds (and at the end).
//
//   Progress progress("eval", frames.size());
//   for (...) { ...; progress.advance(); }
//   progress.finish();
#include <cstdint>
#include <functional>
#include <string>

namespace flexmap {

struct ProgressSettings {
  enum class Mode { kAuto, kBar, kLines };
  Mode mode = Mode::kAuto;         // kAuto: kBar on a TTY, kLines otherwise
  double log_interval_s = 10.0;    // kLines: seconds between lines
  double redraw_interval_s = 0.1;  // kBar: seconds between redraws
  int bar_width = 30;
  std::string unit = "it";
};

class Progress {
 public:
  using Clock = std::function<double()>;                              // seconds, monotonic
  using Sink = std::function<void(const std::string&, bool is_bar)>;  // one rendered line

  Progress(std::string label, int64_t total, ProgressSettings options = {});
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(int64_t n = 1);
  void set_done(int64_t done);
  // Extra text after the numbers, e.g. "loss 0.53 lr 2.0e-04".
  void set_postfix(const std::string& postfix) { postfix_ = postfix; }
  // Emits the final line once (as a log line in both modes; a bar is cleared first).
  void finish();

  // Testing hooks: a fake clock and a capturing sink instead of stderr/spdlog.
  void set_clock(Clock clock);
  void set_sink(Sink sink) { sink_ = std::move(sink); }

  int64_t done() const { return done_; }
  bool bar_mode() const { return bar_mode_; }
  // "eval [=====>    ] 45/100 45% 3.2 it/s ETA 0:00:17 loss 0.5" (bar) or the same without the bar.
  std::string render(bool with_bar) const;

 private:
  void maybe_emit(bool force);

  std::string label_;
  int64_t total_;
  ProgressSettings options_;
  Clock clock_;
  Sink sink_;
  bool bar_mode_ = false;
  bool finished_ = false;
  int64_t done_ = 0;
  double start_ = 0;
  double last_emit_ = 0;
  std::string postfix_;
};

// 17 -> "0:00:17", 3725 -> "1:02:05"; negative or non-finite -> "?".
std::string format_duration(double seconds);

}  // namespace flexmap
