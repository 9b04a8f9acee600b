#pragma once
// Unpacking an uploaded .zip (a DICOM series) into a study's input directory, safely: no entry
// may leave the directory (absolute paths, "..", symbolic links), and the archive's total and
// per-entry sizes and compression ratio are bounded, so a zip bomb is refused before it fills the
// disk. On any refusal nothing of the archive is left behind.
#include <cstdint>
#include <filesystem>
#include <string>

namespace colonflat::server {

struct ZipLimits {
  int64_t max_entries = 20000;                 ///< a CT series has one file per slice
  int64_t max_total_bytes = int64_t(4) << 30;  ///< uncompressed, all entries
  double max_ratio = 100;  ///< uncompressed / compressed, whole archive (DICOM: 1–4)
};

/// Unpacks the zip file at `archive` into `dir` (created). Directory structure is kept; entries
/// that are directories are skipped. Throws InvalidInputError naming the entry and the reason
/// (not a zip, an unsafe name, over a limit, a corrupt entry), IoError if writing fails; `dir`
/// is removed on any error. Returns the number of files written.
int64_t unpack_zip(const std::filesystem::path& archive, const std::filesystem::path& dir,
                   const ZipLimits& limits = {});

/// A name that stays inside its directory: relative, no "..", no empty or "." components, no
/// backslashes or NUL, at most 255 bytes per component.
bool safe_entry_name(const std::string& name);

}  // namespace colonflat::server
