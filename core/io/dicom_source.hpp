#pragma once
// The patient and study attributes that an object derived from a CT series (our Secondary
// Captures) carries over from it, so that a PACS files it under the same patient and study.
#include <filesystem>
#include <string>

namespace colonflat {

/// The Patient and General Study modules of a source instance (PS3.3 C.7.1.1, C.7.2.1), as
/// stored (character set included). Patient data: held in memory to be written into DICOM only,
/// never printed or logged.
struct SourceStudyAttributes {
  std::string specific_character_set;
  std::string patient_name, patient_id, patient_birth_date, patient_sex;
  std::string study_instance_uid, study_date, study_time, referring_physician_name, study_id,
      accession_number, study_description;
};

/// Reads the attributes from the first DICOM file (by name, searched recursively) in `dir`
/// whose StudyInstanceUID is `study_uid` (any study when empty). Files DCMTK cannot read are
/// skipped. Throws InvalidInputError if no DICOM file of that study is found (naming the UID and
/// the directory), IoError if `dir` cannot be listed.
SourceStudyAttributes read_source_study_attributes(const std::filesystem::path& dir,
                                                   const std::string& study_uid = {});

}  // namespace colonflat
