#pragma once
// NIfTI-1 single-file images (.nii, .nii.gz).
// NIfTI's world frame is RAS; these functions convert to and from LPS (x and y negated).
#include <filesystem>

#include "core/io/volume.hpp"

namespace colonflat {

/// Reads a NIfTI-1 `.nii` or `.nii.gz` file (either byte order). Geometry comes from the sform
/// if its code is set, else the qform, else pixdim alone. scl_slope/scl_inter are applied and
/// values rounded to int16 HU. Supported datatypes: uint8, int8, int16, uint16, int32, uint32,
/// float32, float64. 3D only (a 4th dimension of size 1 is accepted).
/// Throws InvalidInputError (bad magic, header, dims, truncated data, ...) or IoError.
Volume read_nifti(const std::filesystem::path& path, const VolumeLimits& limits = {});

/// Writes `volume` as NIfTI-1 int16 with sform and qform (code 1, scanner), gzip-compressed if
/// the name ends in `.gz`. Atomic: the file appears complete or not at all. Throws IoError.
void write_nifti(const Volume& volume, const std::filesystem::path& path);

}  // namespace colonflat
