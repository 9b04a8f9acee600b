// End-to-end precompute (segmentation → centerline → surface → handle removal → opened tubes)
// on a generated phantom; prints each stage's time and the process's peak memory.
//   build/bench/bench_precompute [small|clinical] [strands]
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "core/io/nifti.hpp"
#include "core/phantom/phantom.hpp"
#include "core/study/precompute.hpp"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  using namespace colonflat;
  phantom::PhantomOptions options;
  options.size = phantom::parse_phantom_size(argc > 1 ? argv[1] : "clinical");
  options.strands = argc > 2 ? std::stoi(argv[2]) : 10;
  const fs::path dir =
      fs::temp_directory_path() / ("colonflat-bench-precompute-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    const phantom::Phantom p = phantom::generate_phantom(options);
    write_nifti(p.ct, dir / "ct.nii");
  }
  std::printf("precompute benchmark: %s phantom with %d strands, %u hardware threads\n",
              phantom::to_string(options.size).c_str(), options.strands,
              std::thread::hardware_concurrency());
  const auto start = std::chrono::steady_clock::now();
  const PrecomputeResult r = run_precompute(dir / "ct.nii", dir / "study");
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("%-14s %8s\n", "stage", "time");
  for (const auto& [stage, seconds] : r.timings_s)
    std::printf("%-14s %7.2f s\n", stage.c_str(), seconds);
  std::printf("%-14s %7.2f s\n", "total", total);
  std::printf("peak memory    %7.0f MB\n", double(usage.ru_maxrss) / 1024.0);
  for (const auto& s : r.segments)
    std::printf("segment %d: %.0f mm, genus %d -> %d, %zu faces, %zu handles\n", s.id, s.length_mm,
                s.genus_before, s.genus_after, s.faces, s.handles.size());
  fs::remove_all(dir);
  return 0;
}
