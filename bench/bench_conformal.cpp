// Times the conformal flattening of a ~1M-vertex bumpy, curved colon-like tube (radius 25 mm,
// 1.2 m long) step by step: checks, intrinsic Delaunay, assembly, factorization, the φ and ψ
// solves, the cut, the metrics and the output mesh; then a re-flattening with the kept solver.
//   build/bench/bench_conformal [vertices, default 1000000] [annulus|double]
#include <sys/resource.h>

#include "bench/bench_support.hpp"
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "core/conformal/conformal_map.hpp"
#include "tests/core/conformal/tube_meshes.hpp"

namespace {
using namespace colonflat;

using colonflat::bench::peak_rss_mb;

// Process CPU seconds (all threads): on a machine shared with other jobs, wall time also counts
// the time others held the cores.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  const double vertices = argc > 1 ? std::atof(argv[1]) : 1e6;
  const bool double_covering = argc > 2 && std::string(argv[2]) == "double";
  const double radius = 25, length = 1200;
  // Near-equilateral grid: rings ≈ length / (0.866 · 2πR / around).
  const int around =
      int(std::lround(std::sqrt(vertices * 2 * 3.14159265 * radius * 0.866 / length)));
  const int rings = int(std::lround(vertices / around));
  auto start = std::chrono::steady_clock::now();
  const testing::Tube tube = testing::tube_of(testing::bumpy_grid(around, rings, radius, length));
  std::printf(
      "conformal benchmark: %zu vertices, %zu faces (%d around × %d rings), %u threads, "
      "%s formulation; mesh built in %.2f s\n",
      tube.mesh.n_vertices(), tube.mesh.n_faces(), around, rings,
      std::thread::hardware_concurrency(), double_covering ? "double covering" : "annulus",
      seconds_since(start));

  ConformalOptions options;
  options.height_mm = length;
  options.formulation =
      double_covering ? ConformalFormulation::kDoubleCovering : ConformalFormulation::kAnnulus;
  start = std::chrono::steady_clock::now();
  const double cpu0 = cpu_seconds();
  const ConformalSolver solver(tube.mesh, tube.b0, tube.b1, options);
  const double solve_s = seconds_since(start), solve_cpu = cpu_seconds() - cpu0;
  start = std::chrono::steady_clock::now();
  const double cpu1 = cpu_seconds();
  const FlatMap map = solver.flatten();
  const double flatten_s = seconds_since(start), flatten_cpu = cpu_seconds() - cpu1;

  std::printf("%-14s %8s\n", "step", "seconds");
  for (const auto& [name, s] : map.timings_s) std::printf("%-14s %8.3f\n", name.c_str(), s);
  std::printf("%-14s %8.3f  (solver: %.3f s, flatten: %.3f s; CPU of all threads: %.3f + %.3f s)\n",
              "total", solve_s + flatten_s, solve_s, flatten_s, solve_cpu, flatten_cpu);
  const DistortionReport& d = map.distortion;
  std::printf(
      "W/H %.6f, K mean %.5f p95 %.5f max %.4f, flips %zu, degenerate %zu, coverage "
      "%.9f, conformal energy %.2e, intrinsic flips %ld, peak memory %.0f MB\n",
      d.modulus, d.qc_mean, d.qc_p95, d.qc_max, d.flipped_faces, d.degenerate_faces, d.coverage,
      map.stats.conformal_energy, map.stats.intrinsic_flips, peak_rss_mb());

  std::printf("factor: %.3g nonzeros, %.3g flops, %s ordering\n", map.stats.factor_nonzeros,
              map.stats.factor_flops, map.stats.ordering.c_str());
  start = std::chrono::steady_clock::now();
  const FlatMap again = solver.flatten(2 * length, Eigen::Vector3d(1, 0, 0));
  std::printf("re-flatten with the kept solver (other height and cut): %.3f s, W/H %.6f\n",
              seconds_since(start), again.distortion.modulus);
  return d.flipped_faces == 0 && d.degenerate_faces == 0 ? 0 : 1;
}
