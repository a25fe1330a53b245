#pragma once
// This process's resident memory as Linux reports it in /proc/self/status, for logs and
// benchmarks: now (VmRSS) and the peak (VmHWM) since the start or the last reset.
namespace flexmap {

// MiB; -1 where /proc/self/status has no such line (not Linux).
double resident_mib();
double peak_resident_mib();
// The peak in GiB (-1 as above), as the logs and benchmarks print it.
double peak_resident_gib();

// Starts a new peak period (writes "5" to /proc/self/clear_refs, which resets VmHWM to VmRSS);
// false where that is refused.
bool reset_peak_resident();

}  // namespace flexmap
