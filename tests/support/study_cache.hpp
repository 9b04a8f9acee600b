#pragma once
// Precomputed studies of the small phantom, shared between test processes like the phantoms.
#include "core/study/precompute.hpp"
#include "tests/support/phantom_cache.hpp"

namespace colonflat::testing {

/// Study directory made by run_precompute from small_phantom_dir(seed, strands, collapsed,
/// position).
inline std::filesystem::path small_study_dir(
    uint32_t seed = 1, int strands = 4, bool collapsed = false,
    phantom::PatientPosition position = phantom::PatientPosition::kSupine) {
  namespace fs = std::filesystem;
  const fs::path phantom = small_phantom_dir(seed, strands, collapsed, position);
  // The suffix names the study format the cache holds: a stale cache from an older build is
  // recomputed, not read.
  const fs::path dir = phantom.string() + "-study-v3";
  if (fs::exists(dir / "study.json")) return dir;
  const fs::path tmp = temporary_sibling(dir);
  (void)run_precompute(phantom / "ct.nii.gz", tmp);
  std::error_code ec;
  fs::rename(tmp, dir, ec);  // another process may have won the race: then use its copy
  if (ec) fs::remove_all(tmp, ec);
  return dir;
}

}  // namespace colonflat::testing
