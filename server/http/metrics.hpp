#pragma once
// Prometheus metrics of the service: requests and latency histograms per kind of route, render
// times; the caller adds gauges it owns (cache, queue) when writing the text format.
#include <array>
#include <chrono>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace colonflat::server {

class Metrics {
 public:
  /// Marks the start of a request on this thread (cpp-httplib serves a request on one thread).
  void request_started();
  /// Counts the request under `route` and its status; returns its duration in ms.
  double request_finished(const std::string& route, int status);
  void rendered(double seconds);

  /// The text exposition format (version 0.0.4), with `gauges` appended.
  [[nodiscard]] std::string prometheus(
      const std::vector<std::pair<std::string, double>>& gauges) const;

 private:
  static constexpr std::array<double, 10> kBuckets = {0.005, 0.01, 0.025, 0.05, 0.1,
                                                      0.25,  0.5,  1,     2.5,  10};
  struct Histogram {
    std::array<uint64_t, kBuckets.size()> counts{};
    uint64_t count = 0;
    double sum = 0;
    void observe(double seconds);
  };

  mutable std::mutex mutex_;
  std::map<std::pair<std::string, int>, uint64_t> requests_;  // (route, status) → count
  std::map<std::string, Histogram> latency_;
  Histogram render_;
};

}  // namespace colonflat::server
