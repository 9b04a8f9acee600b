#pragma once
// What every DICOM object colonflat derives from a source study is written with, in one place:
// the source's Patient and General Study modules, LO text made to fit, and the atomic save. The
// Secondary Capture and Structured Report writers use these (DCMTK types are forward declared:
// include DCMTK's own headers to call them).
#include <filesystem>
#include <string>

#include "core/io/dicom_source.hpp"

class DcmItem;
class DcmFileFormat;

namespace colonflat {

/// Puts `source`'s Patient and General Study attributes into `dataset` as stored (the PACS files
/// the object under that patient and study by them); the character set and study description
/// only when the source has them. Throws IoError naming the attribute DCMTK refuses.
void put_source_study_attributes(DcmItem& dataset, const SourceStudyAttributes& source);

/// Free text made to fit LO rather than refused: 64 bytes cut at a UTF-8 boundary, backslashes
/// and control characters made spaces.
std::string fit_lo(std::string value);

/// Saves `file_format` to `file` as explicit VR little endian with file meta information,
/// atomically (a temporary sibling renamed into place). Throws IoError naming the file.
void save_dicom_file(DcmFileFormat& file_format, const std::filesystem::path& file);

}  // namespace colonflat
