#pragma once
// DICOM Comprehensive SR (1.2.840.10008.5.1.4.1.1.88.33) of a content tree given item by item:
// how colonflat's findings report goes back to the PACS as data a clinician's system can read
// (coded concepts, numbers with UCUM units, image references), filed under the source study.
// The writer knows DICOM SR encoding; what the items mean (the codes) is its caller's
// (core/study/findings_sr.hpp). Comprehensive rather than Basic Text SR: the findings carry
// measurements (NUM) and the reader's categories as codes (CODE), which Basic Text SR lacks.
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/dicom_source.hpp"

namespace colonflat {

/// A coded concept: (code value, coding scheme designator, code meaning).
struct SrCode {
  std::string value, scheme, meaning;
};

/// One content item; the children of every item are related to it by CONTAINS (a CONTAINER) or
/// HAS PROPERTIES (any other item).
struct SrItem {
  enum class Type { kContainer, kText, kCode, kNum, kImage };
  Type type = Type::kContainer;
  SrCode name;        ///< the concept name: what the item is
  std::string text;   ///< kText: the value (UT: any length)
  SrCode code;        ///< kCode: the value
  double number = 0;  ///< kNum: the value, written with up to 16 characters (DS)
  SrCode unit;        ///< kNum: the unit, UCUM ({"mm", "UCUM", "mm"})
  /// kImage: the referenced instance (its SOP class, series and instance UIDs).
  std::string sop_class_uid, series_instance_uid, sop_instance_uid;
  std::vector<SrItem> children;

  static SrItem container(SrCode name, std::vector<SrItem> children = {});
  static SrItem text_item(SrCode name, std::string value);
  static SrItem code_item(SrCode name, SrCode value);
  static SrItem num_item(SrCode name, double value, SrCode unit);
  static SrItem image_item(SrCode name, std::string sop_class_uid, std::string series_instance_uid,
                           std::string sop_instance_uid);
};

/// A private coding scheme the tree uses (designator "99…"), identified in the Coding Scheme
/// Identification Sequence so a reader can tell whose codes they are.
struct SrCodingScheme {
  std::string designator, name;
};

/// What identifies the report inside its new series.
struct StructuredReportInstance {
  std::string series_instance_uid;  ///< the new series (new_dicom_uid())
  int series_number = 903;
  std::string series_description;  ///< LO: made to fit 64 characters
  int instance_number = 1;
  std::vector<SrCodingScheme> private_schemes;
};

/// Writes the tree `root` (a CONTAINER: the document title and its content) as one Comprehensive
/// SR instance to `file` (explicit VR little endian, atomically): the source's Patient and
/// General Study modules as they are, Modality SR, CompletionFlag COMPLETE, VerificationFlag
/// UNVERIFIED (the reader signs in the PACS, not here), a new SOPInstanceUID, every referenced
/// image listed in the Current Requested Procedure Evidence Sequence (same study). Returns the
/// SOPInstanceUID. Throws InvalidInputError for a root that is not a container, a code or unit
/// with an empty part, an image item without valid UIDs, a number that is not finite, a source
/// without a valid StudyInstanceUID or an invalid series UID; IoError if DCMTK refuses the tree
/// or the file cannot be written.
std::string write_structured_report(const SrItem& root, const SourceStudyAttributes& source,
                                    const StructuredReportInstance& instance,
                                    const std::filesystem::path& file);

}  // namespace colonflat
