#include "core/io/dicom_source.hpp"

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcdict.h>
#include <dcmtk/dcmdata/dcfilefo.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "core/common/errors.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

std::string text(DcmItem& ds, const DcmTagKey& key) {
  OFString value;
  // getOFStringArray keeps multi-valued attributes whole (e.g. a character set with extensions).
  if (ds.findAndGetOFStringArray(key, value).bad()) return {};
  return value.c_str();
}

SourceStudyAttributes attributes_of(DcmItem& ds) {
  using A = SourceStudyAttributes;
  static const std::pair<std::string A::*, DcmTagKey> fields[] = {
      {&A::specific_character_set, DCM_SpecificCharacterSet},
      {&A::patient_name, DCM_PatientName},
      {&A::patient_id, DCM_PatientID},
      {&A::patient_birth_date, DCM_PatientBirthDate},
      {&A::patient_sex, DCM_PatientSex},
      {&A::study_instance_uid, DCM_StudyInstanceUID},
      {&A::study_date, DCM_StudyDate},
      {&A::study_time, DCM_StudyTime},
      {&A::referring_physician_name, DCM_ReferringPhysicianName},
      {&A::study_id, DCM_StudyID},
      {&A::accession_number, DCM_AccessionNumber},
      {&A::study_description, DCM_StudyDescription}};
  A a;
  for (const auto& [member, key] : fields) a.*member = text(ds, key);
  return a;
}

std::vector<fs::path> files_by_name(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file(ec)) files.push_back(it->path());
  if (ec) throw IoError(dir.string() + ": cannot list directory: " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

SourceStudyAttributes read_source_study_attributes(const fs::path& dir,
                                                   const std::string& study_uid) {
  if (!dcmDataDict.isDictionaryLoaded())
    throw IoError("DCMTK data dictionary is not loaded (set DCMDICTPATH to the path of dicom.dic)");
  for (const fs::path& file : files_by_name(dir)) {
    DcmFileFormat ff;
    // Only the header matters: stop before the pixel data of every file.
    if (ff.loadFileUntilTag(file.c_str(), EXS_Unknown, EGL_noChange, DCM_MaxReadLength,
                            ERM_autoDetect, DCM_PixelData)
            .bad())
      continue;
    SourceStudyAttributes a = attributes_of(*ff.getDataset());
    if (!a.study_instance_uid.empty() && (study_uid.empty() || a.study_instance_uid == study_uid))
      return a;
  }
  throw InvalidInputError(dir.string() + ": no DICOM file of study " +
                          (study_uid.empty() ? std::string("(any)") : study_uid) +
                          " to take the patient and study attributes from");
}

}  // namespace colonflat
