#include <limits>
#include <string>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/axis_ticks.h"
#include "support/catch.h"

using flexmap::evaluation::round_ticks;

TEST_CASE("round ticks: a value axis widened to whole 1-2-5 steps", "[evaluation][axis_ticks]") {
  // The loss curve's former labels: 0 .. 51.48 in fifths (10.30, 20.59, ...).
  const auto loss = round_ticks(0, 51.48, 5);
  CHECK(loss.step == 20);
  CHECK(loss.lo == 0);
  CHECK(loss.hi == 60);
  CHECK(loss.labels == std::vector<std::string>{"0", "20", "40", "60"});
  const auto small = round_ticks(0, 0.87, 5);
  CHECK(small.step == Approx(0.2));
  CHECK(small.hi == Approx(1.0));
  CHECK(small.labels == std::vector<std::string>{"0.0", "0.2", "0.4", "0.6", "0.8", "1.0"});
  const auto fine = round_ticks(0.12, 0.13, 5);
  CHECK(fine.step == Approx(0.002));
  CHECK(fine.labels.front() == "0.120");
  CHECK(fine.labels.back() == "0.130");
  const auto negative = round_ticks(-0.3, 0.3, 4);
  CHECK(negative.labels == std::vector<std::string>{"-0.4", "-0.2", "0.0", "0.2", "0.4"});
}

TEST_CASE("round ticks: a step axis keeps its range and ticks inside it", "[evaluation][axis_ticks]") {
  // The former labels 641 and 1281 of a 3200-step run: now multiples of 500.
  const auto steps = round_ticks(1, 3200, 6, /*widen=*/false);
  CHECK(steps.lo == 1);
  CHECK(steps.hi == 3200);
  CHECK(steps.step == 500);
  CHECK(steps.labels == std::vector<std::string>{"500", "1000", "1500", "2000", "2500", "3000"});
  for (const double v : steps.values) CHECK((v >= 1 && v <= 3200));
  const auto few = round_ticks(20, 100, 6, false);
  CHECK(few.labels == std::vector<std::string>{"20", "40", "60", "80", "100"});
}

TEST_CASE("round ticks: degenerate and bad ranges", "[evaluation][axis_ticks]") {
  const auto flat = round_ticks(5, 5, 5);
  CHECK(flat.lo <= 4);
  CHECK(flat.hi >= 6);
  CHECK(round_ticks(0, 0, 5).labels.size() >= 2);
  CHECK_THROWS_AS(round_ticks(2, 1), flexmap::Error);
  CHECK_THROWS_AS(round_ticks(0, std::numeric_limits<double>::infinity()), flexmap::Error);
  CHECK_THROWS_AS(round_ticks(0, 1, 0), flexmap::Error);
}
