#include "flexmap/core/memory_usage.h"

#include <fstream>
#include <string>

namespace flexmap {

namespace {

// The kB value of one "Name:   1234 kB" line of /proc/self/status, in MiB; -1 when absent.
double status_mib(const std::string& field) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(field, 0) == 0) {
      try {
        return std::stod(line.substr(field.size())) / 1024.0;
      } catch (const std::exception&) {
        return -1;
      }
    }
  }
  return -1;
}

}  // namespace

double resident_mib() { return status_mib("VmRSS:"); }

double peak_resident_mib() { return status_mib("VmHWM:"); }

double peak_resident_gib() {
  const double mib = peak_resident_mib();
  return mib < 0 ? -1 : mib / 1024.0;
}

bool reset_peak_resident() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

}  // namespace flexmap
