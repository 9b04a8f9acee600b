// Times the lumen segmentation with electronic cleansing on a phantom generated in-process and
// prints its accuracy against the phantom's labels and the memory the segmentation itself used.
//   build/bench/bench_segmentation [small|clinical] [repeats]
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>

#include "core/phantom/anatomy.hpp"
#include "core/phantom/phantom.hpp"
#include "core/segmentation/segmentation.hpp"

namespace {
using namespace colonflat;

// Resident-set high-water mark of this process (MB), from /proc (Linux).
double peak_rss_mb() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

// Resets the high-water mark to the current resident set, so that the next peak is the
// segmentation's alone and not the phantom generator's.
void reset_peak_rss() { std::ofstream("/proc/self/clear_refs") << "5"; }

// User + system CPU seconds of this process so far (all threads).
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void print_accuracy(const phantom::Phantom& p, const ColonSegmentation& seg) {
  size_t truth = 0, found = 0, both = 0, fluid = 0, bright = 0;
  for (size_t n = 0; n < seg.lumen.labels.size(); ++n) {
    const int16_t l = p.labels.voxels()[n];
    const bool t = l == phantom::kColonAir || l == phantom::kTaggedFluid;
    const bool s = seg.lumen.labels[n] != 0;
    truth += t, found += s, both += t && s;
    fluid += l == phantom::kTaggedFluid;
    bright += l == phantom::kTaggedFluid && seg.cleansed.voxels()[n] >= -500;
  }
  const double voxel_mm3 = p.ct.geometry().spacing.prod();
  std::printf("lumen %.0f mm3 (truth %.0f, %+.2f%%), Dice %.4f, %zu segment(s):",
              double(found) * voxel_mm3, p.truth.lumen_volume_mm3,
              100.0 * (double(found) * voxel_mm3 / p.truth.lumen_volume_mm3 - 1.0),
              2.0 * double(both) / double(truth + found), seg.segments.size());
  for (const LumenSegment& s : seg.segments) std::printf(" %.0f mm", s.length_mm);
  std::printf("\ntagged-fluid voxels still tissue-like (>= -500 HU) after cleansing: %zu of %zu\n",
              bright, fluid);
}

}  // namespace

int main(int argc, char** argv) {
  phantom::PhantomOptions options;
  options.size = phantom::parse_phantom_size(argc > 1 ? argv[1] : "clinical");
  const int repeats = argc > 2 ? std::stoi(argv[2]) : 3;
  auto start = std::chrono::steady_clock::now();
  const phantom::Phantom p = phantom::generate_phantom(options);
  const auto& d = p.ct.dims();
  std::printf("phantom %s %lldx%lldx%lld generated in %.2f s; %u threads\n",
              phantom::to_string(options.size).c_str(), (long long)d[0], (long long)d[1],
              (long long)d[2], seconds_since(start), std::thread::hardware_concurrency());
  const double base_mb = (reset_peak_rss(), peak_rss_mb());
  double best = 1e30;
  ColonSegmentation seg;
  for (int r = 0; r < repeats; ++r) {
    seg = {};  // free the previous result first: the peak is that of one run
    start = std::chrono::steady_clock::now();
    const double cpu = cpu_seconds();
    seg = segment_colon(p.ct);
    const double s = seconds_since(start);
    best = std::min(best, s);
    std::printf("segment_colon %6.2f s wall %6.2f s CPU %8.1f Mvoxel/s\n", s, cpu_seconds() - cpu,
                double(p.ct.voxels().size()) / s / 1e6);
  }
  std::printf("best %.2f s; peak RSS %.0f MB, %.0f MB above the phantom's %.0f MB\n", best,
              peak_rss_mb(), peak_rss_mb() - base_mb, base_mb);
  print_accuracy(p, seg);
  for (const std::string& w : seg.warnings) std::printf("warning: %s\n", w.c_str());
  return 0;
}
