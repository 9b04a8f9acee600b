#include "core/io/derived_instance.hpp"

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcfilefo.h>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

void set(DcmItem& ds, const DcmTagKey& key, const std::string& value) {
  if (ds.putAndInsertString(key, value.c_str()).bad())
    throw IoError("cannot set " + std::string(DcmTag(key).getTagName()) + " of a derived instance");
}

}  // namespace

void put_source_study_attributes(DcmItem& ds, const SourceStudyAttributes& s) {
  if (!s.specific_character_set.empty())
    set(ds, DCM_SpecificCharacterSet, s.specific_character_set);
  set(ds, DCM_PatientName, s.patient_name);
  set(ds, DCM_PatientID, s.patient_id);
  set(ds, DCM_PatientBirthDate, s.patient_birth_date);
  set(ds, DCM_PatientSex, s.patient_sex);
  set(ds, DCM_StudyInstanceUID, s.study_instance_uid);
  set(ds, DCM_StudyDate, s.study_date);
  set(ds, DCM_StudyTime, s.study_time);
  set(ds, DCM_ReferringPhysicianName, s.referring_physician_name);
  set(ds, DCM_StudyID, s.study_id);
  set(ds, DCM_AccessionNumber, s.accession_number);
  if (!s.study_description.empty()) set(ds, DCM_StudyDescription, s.study_description);
}

std::string fit_lo(std::string value) {
  for (char& c : value)
    if (c == '\\' || static_cast<unsigned char>(c) < 0x20) c = ' ';
  if (value.size() <= 64) return value;
  size_t cut = 64;
  while (cut > 0 && (static_cast<unsigned char>(value[cut]) & 0xC0) == 0x80)
    --cut;  // a UTF-8 boundary: never half a character
  return value.substr(0, cut);
}

void save_dicom_file(DcmFileFormat& ff, const fs::path& file) {
  const fs::path tmp = temporary_sibling(file);
  const OFCondition status =
      ff.saveFile(tmp.c_str(), EXS_LittleEndianExplicit, EET_ExplicitLength, EGL_withoutGL);
  std::error_code ec;
  if (status.bad()) {
    fs::remove(tmp, ec);
    throw IoError("cannot write " + file.string() + ": " + status.text());
  }
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw IoError("cannot write " + file.string() + ": " + ec.message());
  }
}

}  // namespace colonflat
