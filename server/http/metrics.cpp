#include "server/http/metrics.hpp"

#include <sstream>

namespace colonflat::server {

namespace {

thread_local std::chrono::steady_clock::time_point request_start;

void write_histogram(std::ostringstream& out, const std::string& name, const std::string& labels,
                     const std::array<double, 10>& buckets, const std::array<uint64_t, 10>& counts,
                     uint64_t count, double sum) {
  const std::string sep = labels.empty() ? "" : ",";
  uint64_t cumulative = 0;
  for (size_t i = 0; i < buckets.size(); ++i) {
    cumulative += counts[i];
    out << name << "_bucket{" << labels << sep << "le=\"" << buckets[i] << "\"} " << cumulative
        << "\n";
  }
  out << name << "_bucket{" << labels << sep << "le=\"+Inf\"} " << count << "\n";
  out << name << "_sum{" << labels << "} " << sum << "\n";
  out << name << "_count{" << labels << "} " << count << "\n";
}

}  // namespace

void Metrics::Histogram::observe(double seconds) {
  for (size_t i = 0; i < kBuckets.size(); ++i)
    if (seconds <= kBuckets[i]) {
      ++counts[i];
      break;
    }
  ++count;
  sum += seconds;
}

void Metrics::request_started() { request_start = std::chrono::steady_clock::now(); }

double Metrics::request_finished(const std::string& route, int status) {
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - request_start).count();
  std::lock_guard lock(mutex_);
  ++requests_[{route, status}];
  latency_[route].observe(s);
  return 1000 * s;
}

void Metrics::rendered(double seconds) {
  std::lock_guard lock(mutex_);
  render_.observe(seconds);
}

std::string Metrics::prometheus(const std::vector<std::pair<std::string, double>>& gauges) const {
  std::ostringstream out;
  std::lock_guard lock(mutex_);
  out << "# TYPE colonflat_http_requests_total counter\n";
  for (const auto& [key, n] : requests_)
    out << "colonflat_http_requests_total{route=\"" << key.first << "\",status=\"" << key.second
        << "\"} " << n << "\n";
  out << "# TYPE colonflat_http_request_seconds histogram\n";
  for (const auto& [route, h] : latency_)
    write_histogram(out, "colonflat_http_request_seconds", "route=\"" + route + "\"", kBuckets,
                    h.counts, h.count, h.sum);
  out << "# TYPE colonflat_render_seconds histogram\n";
  write_histogram(out, "colonflat_render_seconds", "", kBuckets, render_.counts, render_.count,
                  render_.sum);
  for (const auto& [name, value] : gauges) {
    const bool counter = name.size() > 6 && name.compare(name.size() - 6, 6, "_total") == 0;
    out << "# TYPE " << name << (counter ? " counter\n" : " gauge\n") << name << " " << value
        << "\n";
  }
  return out.str();
}

}  // namespace colonflat::server
