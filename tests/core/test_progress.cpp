#include "flexmap/core/progress.h"
#include "support/catch.h"

using flexmap::Progress;
using flexmap::ProgressSettings;

namespace {

struct Capture {
  double now = 0;
  std::vector<std::pair<std::string, bool>> lines;
};

}  // namespace

TEST_CASE("line mode logs one line per interval with rate and ETA", "[core][progress]") {
  Capture cap;
  ProgressSettings options;
  options.mode = ProgressSettings::Mode::kLines;
  options.log_interval_s = 10.0;
  options.unit = "frame";
  Progress p("eval", 10, options);
  p.set_clock([&] { return cap.now; });
  p.set_sink([&](const std::string& line, bool is_bar) { cap.lines.emplace_back(line, is_bar); });
  for (int i = 0; i < 10; ++i) {
    cap.now += 2.5;  // 0.4 frames per second
    p.advance();
  }
  p.finish();
  // Lines at t = 10 and 20 s (4 and 8 frames done), then the final line at t = 25 s.
  REQUIRE(cap.lines.size() == 3);
  CHECK(cap.lines[0].first == "eval 4/10  40% 2.50 s/frame ETA 0:00:15");
  CHECK(cap.lines[1].first == "eval 8/10  80% 2.50 s/frame ETA 0:00:05");
  CHECK(cap.lines[2].first == "eval 10/10 100% 2.50 s/frame elapsed 0:00:25");
  for (const auto& l : cap.lines) CHECK_FALSE(l.second);
}

TEST_CASE("bar mode draws a bar and ends with a log line", "[core][progress]") {
  Capture cap;
  ProgressSettings options;
  options.mode = ProgressSettings::Mode::kBar;
  options.bar_width = 10;
  options.redraw_interval_s = 0.0;
  Progress p("train", 4, options);
  p.set_clock([&] { return cap.now; });
  p.set_sink([&](const std::string& line, bool is_bar) { cap.lines.emplace_back(line, is_bar); });
  cap.now = 1.0;
  p.set_postfix("loss 0.53");
  p.advance(2);
  REQUIRE(cap.lines.size() == 1);
  CHECK(cap.lines[0].first == "train [=====>    ] 2/4  50% 2.00 it/s ETA 0:00:01 loss 0.53");
  CHECK(cap.lines[0].second);
  p.finish();
  REQUIRE(cap.lines.size() == 3);
  CHECK(cap.lines[1] == std::make_pair(std::string(), true));  // the bar is cleared
  CHECK(cap.lines[2].first == "train 2/4  50% 2.00 it/s ETA 0:00:01 loss 0.53");
  CHECK_FALSE(cap.lines[2].second);
  p.finish();  // a second finish emits nothing
  CHECK(cap.lines.size() == 3);
}

TEST_CASE("unknown totals show count and elapsed time", "[core][progress]") {
  Capture cap;
  ProgressSettings options;
  options.mode = ProgressSettings::Mode::kLines;
  Progress p("scan", 0, options);
  p.set_clock([&] { return cap.now; });
  p.set_sink([&](const std::string& line, bool) { cap.lines.emplace_back(line, false); });
  cap.now = 4.0;
  p.advance(8);
  p.finish();
  REQUIRE(cap.lines.size() == 1);
  CHECK(cap.lines[0].first == "scan 8 2.00 it/s elapsed 0:00:04");
}

TEST_CASE("durations format as h:mm:ss", "[core][progress]") {
  CHECK(flexmap::format_duration(17) == "0:00:17");
  CHECK(flexmap::format_duration(3725) == "1:02:05");
  CHECK(flexmap::format_duration(-1) == "?");
  CHECK(flexmap::format_duration(std::numeric_limits<double>::infinity()) == "?");
}
