#pragma once
// DICOM Secondary Capture Image Storage (1.2.840.10008.5.1.4.1.1.7) of an RGB image derived from
// a study: how colonflat's results go back to the PACS, filed under the source study.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/dicom_source.hpp"

namespace colonflat {

struct SecondaryCaptureImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  ///< width · height · 3 bytes, row 0 at the top
};

/// What identifies one instance inside its new series.
struct SecondaryCaptureInstance {
  std::string series_instance_uid;  ///< the new series (new_dicom_uid()); shared by its instances
  int series_number = 900;          ///< high, to sort after the acquired series
  std::string series_description;   ///< LO: made to fit 64 characters
  int instance_number = 1;
  std::string image_comments;          ///< e.g. "part 2 of 5"; empty: none
  std::string derivation_description;  ///< how the image was made; empty: none
};

/// Writes `image` as one Secondary Capture instance to `file` (explicit VR little endian, with
/// file meta information, atomically): the source's Patient and General Study modules as they
/// are, Modality OT, ConversionType WSD, ImageType DERIVED\SECONDARY, a new SOPInstanceUID,
/// RGB 8 bits with PlanarConfiguration 0. Returns the SOPInstanceUID. Throws InvalidInputError
/// for an empty image, sides beyond 65535, a pixel buffer of the wrong size, a source without a
/// valid StudyInstanceUID or an invalid series UID; IoError if the file cannot be written.
std::string write_secondary_capture(const SecondaryCaptureImage& image,
                                    const SourceStudyAttributes& source,
                                    const SecondaryCaptureInstance& instance,
                                    const std::filesystem::path& file);

}  // namespace colonflat
