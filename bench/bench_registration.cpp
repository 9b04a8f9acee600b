// Registration of the phantom patient's supine and prone scans (issue 16): per seed, both scans
// generated and flattened as the service does, then the exam's registration stage timed (read
// both studies' walls, chart them, the three steps) and every polyp's correspondence measured
// against the truth, beside the naive baseline.
//   build/bench/bench_registration [small|clinical] [seed ...]      (default: small 1 2 3 4 5)
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_support.hpp"
#include "core/exam/series_registration.hpp"
#include "core/phantom/phantom.hpp"
#include "core/study/precompute.hpp"
#include "tests/support/pair_accuracy.hpp"

namespace {
namespace fs = std::filesystem;
using namespace colonflat;

// One polyp's line: what it is, where, and how far off its correspondence is.
void print_polyp(const testing::PolypMatch& m, const phantom::PhantomTruth& supine) {
  const auto p = std::find_if(supine.polyps.begin(), supine.polyps.end(),
                              [&](const auto& q) { return q.id == m.id; });
  std::printf(
      "      polyp %2d %-12s %4.1f mm at %5.0f mm%s%s: error %5.1f mm, naive %5.1f mm, "
      "radius %4.1f mm\n",
      m.id, phantom::to_string(p->kind).c_str(), 2 * p->radius_mm, p->arclength_mm,
      m.submerged_supine ? ", submerged supine" : "", m.submerged_prone ? ", submerged prone" : "",
      m.error_mm, m.naive_mm, m.uncertainty_mm);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each seed's line as it comes (a run takes minutes)
  const phantom::PhantomSize size = phantom::parse_phantom_size(argc > 1 ? argv[1] : "small");
  std::vector<uint32_t> seeds;
  for (int k = 2; k < argc; ++k) seeds.push_back(uint32_t(std::stoul(argv[k])));
  if (seeds.empty()) seeds = {1, 2, 3, 4, 5};
  const fs::path dir =
      fs::temp_directory_path() / ("colonflat-bench-registration-" + std::to_string(::getpid()));
  std::printf("registration benchmark: %s phantom pairs, %u hardware threads\n",
              phantom::to_string(size).c_str(), std::thread::hardware_concurrency());
  std::printf("%-5s %7s %9s %8s %9s %11s %8s %9s\n", "seed", "polyps", "median", "p90", "naive",
              "reg/naive", "within", "stage");
  std::vector<double> all, all_naive;
  double worst_stage = 0;
  for (uint32_t seed : seeds) {
    phantom::PhantomTruth ts, tp;
    const fs::path sd = dir / std::to_string(seed);
    const fs::path a = bench::flattened_scan(sd, size, seed, phantom::PatientPosition::kSupine, ts);
    const fs::path b = bench::flattened_scan(sd, size, seed, phantom::PatientPosition::kProne, tp);
    const auto start = std::chrono::steady_clock::now();
    const exam::SeriesRegistration r = exam::register_series(a, b);
    const double stage = bench::seconds_since(start);
    worst_stage = std::max(worst_stage, stage);
    const StudyWall wa = read_study_wall(a), wb = read_study_wall(b);
    const exam::WallChart ca = exam::wall_chart(wa), cb = exam::wall_chart(wb);
    std::vector<double> errors, naive;
    int within = 0;
    for (const auto& m : testing::polyp_matches(r, wa, ca, cb, ts, tp)) {
      errors.push_back(m.error_mm), naive.push_back(m.naive_mm);
      within += m.error_mm <= m.uncertainty_mm;
      all.push_back(m.error_mm), all_naive.push_back(m.naive_mm);
      print_polyp(m, ts);
    }
    const double med = testing::quantile(errors, 0.5), naive_med = testing::quantile(naive, 0.5);
    std::printf("%-5u %7zu %6.1f mm %5.1f mm %6.1f mm %11.2f %5d/%zu %7.2f s\n", seed,
                errors.size(), med, testing::quantile(errors, 0.9), naive_med, med / naive_med,
                within, errors.size(), stage);
    for (const auto& s : r.steps())
      std::printf("      step %-9s residual %6.2f mm  %6.3f s\n", s.name.c_str(), s.residual_mm,
                  s.seconds);
    fs::remove_all(sd);
  }
  const double med = testing::quantile(all, 0.5), naive_med = testing::quantile(all_naive, 0.5);
  std::printf("all   %7zu %6.1f mm %5.1f mm %6.1f mm %11.2f          %7.2f s (slowest)\n",
              all.size(), med, testing::quantile(all, 0.9), naive_med, med / naive_med,
              worst_stage);
  std::printf("peak memory %.0f MB\n", bench::peak_rss_mb());
  fs::remove_all(dir);
  return 0;
}
