#pragma once
// Shared by the benchmarks: the process's peak resident memory, and a phantom scan generated and
// flattened as the service does.
#include <sys/resource.h>

#include <chrono>
#include <filesystem>

#include "core/phantom/phantom.hpp"
#include "core/study/precompute.hpp"

namespace colonflat::bench {

inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// The phantom scan (size, seed, position) written to `dir`/<position>/phantom and flattened
/// into `dir`/<position>/study; its truth in `truth`. Returns the study directory.
inline std::filesystem::path flattened_scan(const std::filesystem::path& dir,
                                            phantom::PhantomSize size, uint32_t seed,
                                            phantom::PatientPosition position,
                                            phantom::PhantomTruth& truth) {
  phantom::PhantomOptions options;
  options.size = size;
  options.seed = seed;
  options.position = position;
  const std::filesystem::path scan = dir / phantom::to_string(position);
  phantom::write_phantom(phantom::generate_phantom(options), scan / "phantom");
  truth = phantom::read_truth(scan / "phantom" / "truth.json");
  (void)run_precompute(scan / "phantom" / "ct.nii.gz", scan / "study");
  return scan / "study";
}

/// Peak resident set size of this process so far, in MB.
inline double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;
}

}  // namespace colonflat::bench
