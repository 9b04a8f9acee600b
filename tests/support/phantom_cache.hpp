#pragma once
// Generated phantoms shared between test processes: each variant is written once into the
// build tree (atomically, so parallel ctest processes never see a half-written one).
#include <filesystem>
#include <string>

#include "core/common/atomic_file.hpp"
#include "core/phantom/colon_path.hpp"
#include "core/phantom/phantom.hpp"
#include "tests/support/json_file.hpp"

#ifndef COLONFLAT_TEST_DATA_DIR
#error "COLONFLAT_TEST_DATA_DIR must point to a writable cache directory"
#endif

namespace colonflat::testing {

/// A truth.json cached before the truth had the anatomy (issue 15) gets it: the path, and so the
/// regions, do not depend on the options, and the volumes are unchanged.
inline void add_missing_anatomy(const std::filesystem::path& truth_json) {
  nlohmann::json truth = read_json(truth_json);
  if (truth.at("colon").contains("anatomy")) return;
  const phantom::ColonPath path(phantom::anatomical_colon_controls(), 1.0);
  truth["colon"]["anatomy"] = phantom::anatomy_json(phantom::anatomical_regions(path));
  write_file_atomically(truth_json, truth.dump());
}

/// Directory holding ct.nii.gz, labels.nii.gz, dicom/ and truth.json of the small phantom.
inline std::filesystem::path small_phantom_dir(uint32_t seed = 1, int strands = 4,
                                               bool collapsed = false) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(COLONFLAT_TEST_DATA_DIR) /
                       ("phantom-small-s" + std::to_string(seed) + "-h" + std::to_string(strands) +
                        (collapsed ? "-collapsed" : ""));
  if (fs::exists(dir / "truth.json")) {
    add_missing_anatomy(dir / "truth.json");
    return dir;
  }
  fs::create_directories(dir.parent_path());
  phantom::PhantomOptions options;
  options.seed = seed;
  options.strands = strands;
  options.collapsed = collapsed;
  const fs::path tmp = temporary_sibling(dir);
  phantom::write_phantom(phantom::generate_phantom(options), tmp);
  std::error_code ec;
  fs::rename(tmp, dir, ec);  // another process may have won the race: then use its copy
  if (ec) fs::remove_all(tmp, ec);
  return dir;
}

}  // namespace colonflat::testing
