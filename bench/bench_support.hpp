#pragma once
// Shared by the benchmarks: the process's peak resident memory.
#include <sys/resource.h>

namespace colonflat::bench {

/// Peak resident set size of this process so far, in MB.
inline double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;
}

}  // namespace colonflat::bench
