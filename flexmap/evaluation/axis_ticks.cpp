#include "flexmap/evaluation/axis_ticks.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "flexmap/core/error.h"

namespace flexmap::evaluation {

AxisTicks round_ticks(double lo, double hi, int max_ticks, bool widen) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi) {
    throw input_error("axis ticks", fmt::format("bad range [{}, {}]", lo, hi));
  }
  if (max_ticks < 1) throw input_error("axis ticks", fmt::format("max_ticks {} < 1", max_ticks));
  if (hi - lo <= 0) {
    const double unit = lo == 0 ? 1.0 : std::pow(10.0, std::floor(std::log10(std::fabs(lo))));
    lo -= unit;
    hi += unit;
  }
  // The smallest step of the 1-2-5 series whose ticks leave at most max_ticks intervals.
  const double raw = (hi - lo) / max_ticks;
  double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  AxisTicks t;
  double first = 0;
  long long count = 0;
  for (;; magnitude *= 10) {
    bool found = false;
    for (const double m : {1.0, 2.0, 5.0}) {
      const double step = m * magnitude;
      // first and last tick: outside the data when widening, inside it otherwise
      const double a = widen ? std::floor(lo / step + 1e-9) * step : std::ceil(lo / step - 1e-9) * step;
      const double b = widen ? std::ceil(hi / step - 1e-9) * step : std::floor(hi / step + 1e-9) * step;
      if (std::llround((b - a) / step) <= max_ticks) {
        t.step = step, t.lo = widen ? a : lo, t.hi = widen ? b : hi, found = true;
        first = a, count = std::llround((b - a) / step);
        break;
      }
    }
    if (found) break;
  }
  const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(t.step) + 1e-9)));
  for (long long i = 0; i <= count; ++i) {
    double v = first + static_cast<double>(i) * t.step;
    if (std::fabs(v) < t.step * 1e-9) v = 0;  // no "-0.00"
    t.values.push_back(v);
    t.labels.push_back(fmt::format("{:.{}f}", v, decimals));
  }
  return t;
}

}  // namespace flexmap::evaluation
