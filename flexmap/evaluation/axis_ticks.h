#pragma once
// Axis ticks at round values for the project's plots (loss curves, metric plots): steps of 1, 2 or
// 5 times a power of ten, labels with as many decimals as the step needs.
#include <string>
#include <vector>

namespace flexmap::evaluation {

struct AxisTicks {
  double lo = 0, hi = 1;            // the axis range (widened: to whole steps; else the data's)
  double step = 1;                  // 1, 2 or 5 x 10^k
  std::vector<double> values;       // the multiples of step in [lo, hi], ascending
  std::vector<std::string> labels;  // values[i] with the decimals step needs (step 0.05: "0.25")
};

// Ticks for data spanning [lo, hi]: the smallest step of the 1-2-5 series that leaves at most
// `max_ticks` (>= 1) intervals between ticks. widen: the axis becomes [lo, hi] rounded outwards to
// whole steps (a value axis starting at a tick); else it stays [lo, hi] and the ticks are the
// multiples of step inside it (a step axis). lo == hi gets one unit of its magnitude either side.
// Throws flexmap::Error for non-finite bounds, lo > hi or max_ticks < 1.
AxisTicks round_ticks(double lo, double hi, int max_ticks = 5, bool widen = true);

}  // namespace flexmap::evaluation
