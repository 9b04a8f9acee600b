#pragma once
// Shared by the libFuzzer targets: a per-process scratch folder for the input files.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/io/volume.hpp"

namespace colonflat::fuzz {

/// A folder unique to this process, removed at exit.
inline const std::filesystem::path& work_dir() {
  static const std::filesystem::path dir = [] {
    const auto d =
        std::filesystem::temp_directory_path() / ("colonflat-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(work_dir(), ec);
    });
    return d;
  }();
  return dir;
}

/// Writes the fuzzer's bytes to `name` in the scratch folder and returns its path.
inline std::filesystem::path write_input(const std::string& name, const uint8_t* data,
                                         size_t size) {
  const auto path = work_dir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) std::abort();  // the harness itself is broken, not the reader
  return path;
}

/// Small limits: mutated dims must not let a reader allocate gigabytes (libFuzzer's -rss_limit).
inline VolumeLimits limits() {
  VolumeLimits l;
  l.max_voxels = 1u << 24;
  return l;
}

/// A returned volume must be consistent; anything else is a reader bug.
inline void check(const Volume& v) {
  if (v.voxels().size() != v.geometry().voxel_count()) std::abort();
}

}  // namespace colonflat::fuzz
