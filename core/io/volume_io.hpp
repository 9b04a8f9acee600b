#pragma once
// One entry point for reading a CT volume in any supported format.
#include <filesystem>
#include <string>

#include "core/io/volume.hpp"

namespace colonflat {

enum class VolumeFormat { kNifti, kMetaImage, kDicomSeries };

/// Picks the format from the path: a directory is a DICOM series; `.nii`, `.nii.gz` NIfTI;
/// `.mhd`, `.mha` MetaImage. Throws InvalidInputError for anything else or a missing path.
VolumeFormat detect_volume_format(const std::filesystem::path& path);

std::string to_string(VolumeFormat format);

/// Reads `path` with the reader for its format. Throws InvalidInputError or IoError.
Volume read_volume(const std::filesystem::path& path, const VolumeLimits& limits = {});

}  // namespace colonflat
