// Times the phantom generator and every volume reader/writer on one phantom, and prints
// a table with throughput and the process's peak memory.
//   build/bench/bench_volume_io [small|clinical]
#include <sys/resource.h>

#include "bench/bench_support.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include "core/io/dicom.hpp"
#include "core/io/metaimage.hpp"
#include "core/io/nifti.hpp"
#include "core/phantom/phantom.hpp"

namespace {
namespace fs = std::filesystem;
using namespace colonflat;

using colonflat::bench::peak_rss_mb;

void row(const char* stage, double voxels, const std::function<void()>& work) {
  const auto start = std::chrono::steady_clock::now();
  work();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%-28s %8.2f s %10.1f Mvoxel/s %9.0f MB peak\n", stage, s, voxels / s / 1e6,
              peak_rss_mb());
}

}  // namespace

int main(int argc, char** argv) {
  phantom::PhantomOptions options;
  options.size = phantom::parse_phantom_size(argc > 1 ? argv[1] : "clinical");
  const fs::path dir =
      fs::temp_directory_path() / ("colonflat-bench-io-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const double voxels = double(phantom::phantom_geometry(options.size).voxel_count());
  std::printf("volume I/O benchmark: %s phantom, %.0f Mvoxel, %u threads\n",
              phantom::to_string(options.size).c_str(), voxels / 1e6,
              std::thread::hardware_concurrency());
  std::printf("%-28s %10s %19s %14s\n", "stage", "time", "throughput", "memory");
  phantom::Phantom p;
  row("generate phantom", voxels, [&] { p = phantom::generate_phantom(options); });
  row("write NIfTI .nii.gz", voxels, [&] { write_nifti(p.ct, dir / "ct.nii.gz"); });
  row("write NIfTI .nii", voxels, [&] { write_nifti(p.ct, dir / "ct.nii"); });
  row("write MetaImage .mha", voxels, [&] { write_metaimage(p.ct, dir / "ct.mha"); });
  row("write DICOM series", voxels, [&] { write_dicom_series(p.ct, dir / "dicom"); });
  row("read NIfTI .nii.gz", voxels, [&] { (void)read_nifti(dir / "ct.nii.gz"); });
  row("read NIfTI .nii", voxels, [&] { (void)read_nifti(dir / "ct.nii"); });
  row("read MetaImage .mha", voxels, [&] { (void)read_metaimage(dir / "ct.mha"); });
  row("read DICOM series", voxels, [&] { (void)read_dicom_series(dir / "dicom"); });
  fs::remove_all(dir);
  return 0;
}
