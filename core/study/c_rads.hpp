#pragma once
// The C-RADS colonic ("C") category of a CT colonography exam and of each of its findings, after
// the ACR CT Colonography Reporting and Data System (Zalis et al., Radiology 2005;236:3-9).
// Extracolonic ("E") categories are outside what colonflat sees and are not given.
//
// The rule, as implemented (sizes are the largest diameter measured between two wall points in
// 3D, in mm, compared as measured: no rounding, so 9.9 mm is 6-9 mm and 10.0 mm is >= 10 mm):
//   per finding   reader-declared mass, or size >= 30 mm (C-RADS: a mass)      C4
//                 10 mm <= size < 30 mm                                       C3
//                 6 mm <= size < 10 mm                                        C2
//                 size < 6 mm (diminutive: C-RADS does not report them)       C1
//                 no size measured (and not a mass)                           none: unmeasured
//   exam          any C4 finding                                              C4
//                 any C3 finding, or >= 3 findings of 6-9 mm                  C3
//                 1 or 2 findings of 6-9 mm                                   C2
//                 otherwise                                                   C1
//   inadequate    C-RADS C0 is an inadequate study (e.g. a segment collapsed on both views).
//                 colonflat has one view and cannot know whether another view showed the
//                 collapsed stretch, so it does not call every gap C0: the exam is inadequate
//                 when the flattened images show less than kAdequateCoverage of the colon's
//                 length (the gaps' straight lengths and the unflattened segments count as not
//                 shown). An inadequate exam is C0 unless a finding makes it C3 or C4: those
//                 send the patient to colonoscopy, which also sees the wall CT did not.
//   unmeasured    a finding without a size cannot be placed by size; it counts towards no
//                 category and the exam says how many there are (its category may then be too
//                 low: the reader must measure them).
#include <optional>
#include <string>
#include <vector>

namespace colonflat {

enum class CRadsCategory { kC0 = 0, kC1, kC2, kC3, kC4 };

/// "C0" … "C4".
std::string to_string(CRadsCategory category);
/// The category's name in C-RADS ("Inadequate study", "Normal colon or benign lesion", …).
std::string c_rads_meaning(CRadsCategory category);

/// The share of the colon's length the flattened images must show for an adequate exam.
inline constexpr double kAdequateCoverage = 0.9;
/// C-RADS's size thresholds (mm): 6-9 mm intermediate, >= 10 mm advanced, >= 30 mm a mass.
inline constexpr double kIntermediateMm = 6, kAdvancedMm = 10, kMassMm = 30;

/// What C-RADS needs of one finding.
struct CRadsFinding {
  std::optional<double> size_mm;  ///< largest 3D diameter; none: not measured
  bool mass = false;              ///< the reader declares it a colonic mass
};

/// The finding's own category (the rule above); none when it is unmeasured and not a mass.
/// Throws InvalidInputError for a size that is negative or not finite.
std::optional<CRadsCategory> c_rads_category(const CRadsFinding& finding);

struct CRadsExam {
  CRadsCategory category = CRadsCategory::kC1;
  /// The category the findings give, before inadequacy (equal to category when adequate).
  CRadsCategory findings_category = CRadsCategory::kC1;
  bool inadequate = false;  ///< coverage < kAdequateCoverage
  int intermediate = 0;     ///< findings of 6-9 mm
  int unmeasured = 0;       ///< findings without a size (and not a mass)
};

/// The exam's category from all its findings and the share of the colon shown (0 to 1).
/// Throws InvalidInputError for a bad size (as c_rads_category) or a coverage outside [0, 1].
CRadsExam c_rads_exam(const std::vector<CRadsFinding>& findings, double coverage);

}  // namespace colonflat
