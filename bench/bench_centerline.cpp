// Times centerline extraction on a generated phantom's lumen (air ∪ tagged fluid) and prints
// the time per run (and when each step ended: distance fields, ends, voxel path, spline), the
// process's peak memory and the agreement with the phantom's truth.
//   build/bench/bench_centerline [small|clinical] [runs]
#include <sys/resource.h>

#include "bench/bench_support.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "core/centerline/centerline.hpp"
#include "core/phantom/anatomy.hpp"
#include "core/phantom/phantom.hpp"

namespace {
using namespace colonflat;
using Eigen::Vector3d;

using colonflat::bench::peak_rss_mb;

LabelVolume lumen_of(const phantom::Phantom& p) {
  LabelVolume lumen(p.labels.geometry());
  for (size_t n = 0; n < lumen.labels.size(); ++n) {
    const int16_t l = p.labels.voxels()[n];
    lumen.labels[n] = (l == phantom::kColonAir || l == phantom::kTaggedFluid) ? 1 : 0;
  }
  return lumen;
}

// Mean and largest distance from the samples to the truth polyline.
std::pair<double, double> distance_to_truth(const Centerline& line,
                                            const phantom::PhantomTruth& truth) {
  double sum = 0, worst = 0;
  for (const Vector3d& p : line.points()) {
    double best = 1e300;
    for (size_t i = 0; i + 1 < truth.centerline.size(); ++i) {
      const Vector3d a = truth.centerline[i].point_lps, ab = truth.centerline[i + 1].point_lps - a;
      const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (p - a - t * ab).norm());
    }
    sum += best, worst = std::max(worst, best);
  }
  return {sum / double(line.size()), worst};
}

}  // namespace

int main(int argc, char** argv) {
  phantom::PhantomOptions options;
  options.size = phantom::parse_phantom_size(argc > 1 ? argv[1] : "clinical");
  const int runs = argc > 2 ? std::max(1, std::stoi(argv[2])) : 3;
  std::printf("centerline benchmark: %s phantom, %u hardware threads\n",
              phantom::to_string(options.size).c_str(), std::thread::hardware_concurrency());
  const phantom::Phantom p = phantom::generate_phantom(options);
  const LabelVolume lumen = lumen_of(p);
  std::vector<double> seconds;
  std::vector<Centerline> lines;
  for (int run = 0; run < runs; ++run) {
    const auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    // The stage reports progress at the end of each step: fields, ends, path, spline.
    std::vector<double> marks;
    lines = extract_centerlines(lumen, {1}, {}, [&](std::string_view, double f) {
      if (f > 0) marks.push_back(elapsed());
    });
    seconds.push_back(elapsed());
    std::printf("run %d: %6.2f s (steps ends at", run + 1, seconds.back());
    for (double m : marks) std::printf(" %.2f", m);
    std::printf(" s) %6.0f MB peak\n", peak_rss_mb());
  }
  std::sort(seconds.begin(), seconds.end());
  const auto [mean_mm, max_mm] = distance_to_truth(lines.at(0), p.truth);
  std::printf(
      "median %.2f s, best %.2f s; length %.1f mm (truth %.1f, %+.2f%%), distance to the "
      "true centerline mean %.2f max %.2f mm\n",
      seconds[seconds.size() / 2], seconds.front(), lines[0].length_mm(), p.truth.colon_length_mm,
      100 * (lines[0].length_mm() / p.truth.colon_length_mm - 1), mean_mm, max_mm);
  return 0;
}
