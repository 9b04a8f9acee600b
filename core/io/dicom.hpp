#pragma once
// DICOM CT series (DCMTK).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "core/io/volume.hpp"

namespace colonflat {

/// Reads the CT series in directory `dir` (searched recursively; non-DICOM files are skipped).
/// Files are grouped by SeriesInstanceUID; with several series, the CT series with most slices is
/// chosen and a warning added to Volume::warnings. Slices are ordered by their position along the
/// slice normal (ImagePositionPatient · (row × column of ImageOrientationPatient)), never by file
/// name or InstanceNumber. RescaleSlope/RescaleIntercept are applied per slice; signed and unsigned
/// pixel data, 8 or 16 bits allocated, and DCMTK-decodable compressed transfer syntaxes are read.
/// The result is always right-handed: direction = (row, column, row × column) of the orientation.
/// Throws InvalidInputError for: no DICOM files, no CT series (names the modality found),
/// missing required tags, inconsistent rows/columns/spacing/orientation, duplicated slices
/// (names the position), missing slices (names the gap), non-uniform spacing, gantry tilt,
/// damaged or truncated DICOM files, unreadable pixel data; and the memory guard of `limits`
/// before allocating. IoError if `dir` cannot be listed. Messages name the file and the tag.
/// Thread-safe: concurrent calls on different directories are fine.
Volume read_dicom_series(const std::filesystem::path& dir, const VolumeLimits& limits = {});

/// True if `uid` is a syntactically valid DICOM UID: 1-64 characters, digits in dot-separated
/// components, no empty component, no leading zero in a component of more than one digit.
bool valid_dicom_uid(std::string_view uid);

/// A new globally unique UID under DCMTK's site root (for derived series and instances).
std::string new_dicom_uid();

struct DicomWriteOptions {
  /// Store unsigned pixels with RescaleIntercept `unsigned_intercept` (the phantom's form);
  /// otherwise signed pixels with intercept 0.
  bool unsigned_pixels = true;
  double unsigned_intercept = -1024.0;
  /// If non-zero, file names are a pseudo-random permutation of the slice order (tests that
  /// readers sort by geometry); 0 names files in slice order.
  uint32_t shuffle_seed = 0;
};

/// Writes `volume` as a CT Image Storage series, one file per k-slice (explicit VR little endian,
/// IM00001.dcm, ...), into `dir`. `dir` is created; if it exists it may hold only .dcm files (an
/// earlier series), and is then replaced as a whole; anything else is an InvalidInputError, so a
/// mistyped path never wipes a folder. UIDs come from volume.metadata(), generated where empty
/// (a new SOPInstanceUID for every file); invalid UIDs, or a patient ID/name that DICOM cannot
/// hold unchanged, are an InvalidInputError. Voxel values that the unsigned form cannot hold are
/// an InvalidInputError, raised before anything is written. A left-handed volume (direction
/// determinant −1) is stored with its slices along −normal; read back, it is the same image in
/// the same place with k reversed. The series appears complete or not at all (written to a
/// temporary sibling directory, flushed, then renamed). Throws IoError on write failures.
void write_dicom_series(const Volume& volume, const std::filesystem::path& dir,
                        const DicomWriteOptions& options = {});

}  // namespace colonflat
