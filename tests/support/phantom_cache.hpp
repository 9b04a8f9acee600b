#pragma once
// Generated phantoms shared between test processes: each variant is written once into the
// build tree (atomically, so parallel ctest processes never see a half-written one).
#include <filesystem>
#include <string>

#include "core/common/atomic_file.hpp"
#include "core/phantom/phantom.hpp"

#ifndef COLONFLAT_TEST_DATA_DIR
#error "COLONFLAT_TEST_DATA_DIR must point to a writable cache directory"
#endif

namespace colonflat::testing {

/// Moves `data` (a server's data directory, the server stopped) into the cache at `cached`,
/// atomically: a copy is renamed into place; if another test process published first, its copy
/// is kept.
inline void publish_cached_directory(const std::filesystem::path& data,
                                     const std::filesystem::path& cached) {
  namespace fs = std::filesystem;
  const fs::path tmp = temporary_sibling(cached);
  fs::copy(data, tmp, fs::copy_options::recursive);
  std::error_code ec;
  fs::rename(tmp, cached, ec);
  if (ec) fs::remove_all(tmp, ec);
  fs::remove_all(data);
}

/// Directory holding ct.nii.gz, labels.nii.gz, dicom/ and truth.json of the small phantom.
/// `position`: the supine scan, or the prone scan of the same patient.
inline std::filesystem::path small_phantom_dir(
    uint32_t seed = 1, int strands = 4, bool collapsed = false,
    phantom::PatientPosition position = phantom::PatientPosition::kSupine) {
  namespace fs = std::filesystem;
  const bool prone = position == phantom::PatientPosition::kProne;
  const fs::path dir = fs::path(COLONFLAT_TEST_DATA_DIR) /
                       ("phantom-small-s" + std::to_string(seed) + "-h" + std::to_string(strands) +
                        (collapsed ? "-collapsed" : "") + (prone ? "-prone" : ""));
  if (fs::exists(dir / "truth.json")) return dir;
  fs::create_directories(dir.parent_path());
  phantom::PhantomOptions options;
  options.seed = seed;
  options.strands = strands;
  options.collapsed = collapsed;
  options.position = position;
  const fs::path tmp = temporary_sibling(dir);
  phantom::write_phantom(phantom::generate_phantom(options), tmp);
  std::error_code ec;
  fs::rename(tmp, dir, ec);  // another process may have won the race: then use its copy
  if (ec) fs::remove_all(tmp, ec);
  return dir;
}

}  // namespace colonflat::testing
