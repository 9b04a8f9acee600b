#pragma once
// Wall-clock timing of the stage's steps, reported in FlatMap::timings_s.
#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace colonflat::conformal {

using Timings = std::vector<std::pair<std::string, double>>;

/// Adds `seconds` to the entry `name` (appended if new).
inline void add_timing(Timings& timings, const std::string& name, double seconds) {
  for (auto& [n, t] : timings)
    if (n == name) {
      t += seconds;
      return;
    }
  timings.emplace_back(name, seconds);
}

class Stopwatch {
 public:
  /// Seconds since construction or the last lap.
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - start_).count();
    start_ = now;
    return s;
  }
  /// Appends (name, lap()) to `timings` (adding to an existing entry of that name).
  void record(Timings& timings, const std::string& name) { add_timing(timings, name, lap()); }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace colonflat::conformal
