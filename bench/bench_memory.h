#pragma once
// The process's peak resident set (getrusage), as the benchmarks report it.
#include <sys/resource.h>

namespace flexmap::bench {

inline double peak_rss_gib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / (1024.0 * 1024.0);  // ru_maxrss is KiB on Linux
}

}  // namespace flexmap::bench
