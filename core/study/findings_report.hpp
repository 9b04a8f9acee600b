#pragma once
// The findings report of one exam, typed: every finding the reader marked (where, how large, its
// C-RADS category, the reader's comment), the exam's C-RADS category, and the wall no image shows
// (the collapsed gaps and the segments that could not be flattened), stated, never dropped. The
// SC findings page, the DICOM SR and the API's report resource (the viewer's printable page) are
// renderings of this one value.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/study/c_rads.hpp"
#include "core/study/colon_anatomy.hpp"
#include "core/study/colon_layout.hpp"

namespace colonflat {

/// The reader's verdict on a finding in another series of the exam (another patient position):
/// the finding looked for where the registration predicts it, and seen there or not.
struct OtherPositionVerdict {
  std::string series;    ///< the other series (study id)
  std::string position;  ///< its posture ("prone", …); empty when unknown
  bool seen = false;
};

struct ReportFinding {
  int number = 0;  ///< 1, 2, … in the order of the annotations
  std::string id, label, comment, author;
  int segment_id = 0;
  std::string anatomy;  ///< the colon region ("sigmoid", …); empty when none is known
  /// Along the centerline from the anal verge: the annotation's from_anal_verge_mm when given,
  /// else its colon_mm (measured from the centerline's rectal end, the nearest the CT shows to
  /// the anal verge).
  double from_anal_verge_mm = 0;
  std::optional<double> size_mm;  ///< largest diameter between two wall points in 3D
  bool mass = false;              ///< the reader declares it a colonic mass
  Eigen::Vector3d point_lps = Eigen::Vector3d::Zero();  ///< the wall point (DICOM patient, mm)
  double u_mm = 0, v_mm = 0;                            ///< where its segment's image shows it
  std::optional<CRadsCategory> category;                ///< none: unmeasured (c_rads.hpp)
  std::string position;  ///< the posture of the series it was marked on ("supine"; "" unknown)
  std::optional<OtherPositionVerdict> other_position;  ///< none: not compared
};

struct FindingsReport {
  std::vector<ReportFinding> findings;
  CRadsExam exam;
  std::vector<ColonGap> gaps;          ///< collapsed stretches, anal end first
  std::vector<ColonSpan> unflattened;  ///< segments shown by no flattened image
  double colon_length_mm = 0;          ///< segments and gaps
  double coverage = 0;                 ///< the share of the colon's length the images show
  std::string anatomy_undecided;       ///< why the colon's regions could not be named, or ""
};

/// A region of the colon as the annotations name it, with its SNOMED CT concept.
struct ColonRegionTerm {
  const char* key;       ///< "rectum", "sigmoid", …, "cecum"
  const char* name;      ///< "sigmoid colon"
  const char* sct_code;  ///< SNOMED CT concept id ("60184004")
};
/// The region named `key`; nullptr for a name colonflat does not know (shown as given).
const ColonRegionTerm* colon_region_term(const std::string& key);

/// The report of the annotations (each the API's annotation object: id, segment, u, v,
/// point_lps, colon_mm, label, author; optional comment, mass (bool), size {mm}, anatomy,
/// from_anal_verge_mm, position, other_position {series, position, seen}) on the colon laid out as
/// `layout` with the regions `anatomy`: an annotation without its region (one saved before regions
/// were named) gets the region at its colon_mm. Throws InvalidInputError naming the annotation (its
/// number and id) and the field that is missing or mistyped, and for a segment the layout does not
/// hold.
FindingsReport findings_report(const std::vector<nlohmann::json>& annotations,
                               const ColonLayout& layout, const ColonAnatomy& anatomy);

/// The report as lines of plain ASCII text, the first a title: the SC findings page.
std::vector<std::string> findings_report_lines(const FindingsReport& report);

/// The reader's comparison in words: "seen on supine and prone", "supine only: not seen prone";
/// empty when the finding was not looked for in another position.
std::string finding_positions_text(const ReportFinding& finding);

/// "42.3 cm from the anal verge, descending colon (segment 1)"; the region
/// is left out when the finding has none: a finding's location in words.
std::string finding_location_text(const ReportFinding& finding);

}  // namespace colonflat
