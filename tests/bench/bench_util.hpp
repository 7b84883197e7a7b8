// Small helpers shared by the benchmarks: wall time and peak resident memory of this process.
#pragma once

#include <sys/resource.h>

#include <chrono>

namespace mvalign::bench {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

inline double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux reports kB
}

}  // namespace mvalign::bench
