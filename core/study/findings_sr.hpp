#pragma once
// The findings report (findings_report.hpp) as a DICOM SR content tree, with its codes: what each
// item means, in one place. The tree (colonflat's own template; DICOM has no CT colonography
// reading template) is:
//
//   CONTAINER (18748-4, LN, "Diagnostic Imaging Report")
//     CODE      (112222, DCM, "Colon Overall Assessment") = C0 … C4 (112240 … 112244, DCM)
//     NUM       (COVERAGE, 99COLONFLAT, "Colon shown by flattened images")  %  (UCUM "%")
//     CONTAINER (121071, DCM, "Finding")                            one per finding, in order
//       TEXT    (112039, DCM, "Tracking Identifier")  = "finding N" (and the annotation's id)
//       TEXT    (121071, DCM, "Finding")              = the reader's label, when given
//       CODE    (363698007, SCT, "Finding Site")      = the colon region (SNOMED CT), when given
//       TEXT    (LOCATION, 99COLONFLAT, "Location along the colon") = the location in words
//       NUM     (112233, DCM, "Distance from anus")   mm (UCUM "mm")
//       NUM     (81827009, SCT, "Diameter")           mm, the largest 3D diameter, when measured
//       CODE    (CRADS, 99COLONFLAT, "C-RADS category of finding") = C1 … C4, when categorised
//       TEXT    (121106, DCM, "Comment")              = the reader's comment, when given
//       TEXT    (POSITIONS, 99COLONFLAT, "Patient positions the finding is seen in")
//                 = "seen on supine and prone" / "supine only: not seen prone", when compared
//       IMAGE   (121080, DCM, "Best illustration of finding")  the flattened crop, then the
//                                                              endoluminal view (key images)
//     CONTAINER (NOTSHOWN, 99COLONFLAT, "Colon not shown")   one per gap or unflattened segment
//       TEXT    (121106, DCM, "Comment")              = what is not shown and why
//       NUM     (112233, DCM, "Distance from anus")   mm, where it starts
//       NUM     (410668003, SCT, "Length")            mm
//
// 99COLONFLAT is colonflat's private coding scheme, identified in the SR (kColonflatScheme).
#include <string>
#include <vector>

#include "core/io/structured_report.hpp"
#include "core/study/findings_report.hpp"

namespace colonflat {

inline constexpr const char* kColonflatScheme = "99COLONFLAT";

/// The key images of one finding, as written (Secondary Captures of the key images series).
struct FindingKeyImages {
  std::string series_instance_uid;
  std::string flat_sop_instance_uid;         ///< the flattened image around the finding
  std::string endoluminal_sop_instance_uid;  ///< the endoluminal 3D view at it
};

/// The DICOM code of a C-RADS category (112240 … 112244, DCM).
SrCode c_rads_code(CRadsCategory category);

/// The tree above. `key_images` holds one entry per finding (by index) or is empty (no key
/// images referenced); InvalidInputError for any other length.
SrItem findings_sr_tree(const FindingsReport& report,
                        const std::vector<FindingKeyImages>& key_images);

/// The coding scheme identification the tree needs (99COLONFLAT).
std::vector<SrCodingScheme> findings_sr_schemes();

}  // namespace colonflat
