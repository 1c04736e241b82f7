#pragma once
/// Time inside the core: int64 nanoseconds (suffix _ns). Seconds appear only at the boundaries.
#include <chrono>
#include <cmath>
#include <cstdint>

namespace clic {

constexpr int64_t kNsPerSec = 1000000000;

/// Seconds (double) to nanoseconds, rounded to the nearest nanosecond.
inline int64_t SecToNs(double seconds) { return static_cast<int64_t>(std::llround(seconds * 1e9)); }

/// Nanoseconds to seconds (double); exact to ~0.1 ns for |t| < 1e6 s.
inline double NsToSec(int64_t ns) {
  // Split so that large absolute stamps (Unix time) keep sub-microsecond precision.
  const int64_t sec = ns / kNsPerSec;
  const int64_t rem = ns % kNsPerSec;
  return static_cast<double>(sec) + static_cast<double>(rem) * 1e-9;
}

/// Wall seconds since `since` on the steady clock (the stage timings).
inline double SecondsSince(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace clic
