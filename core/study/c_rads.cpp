#include "core/study/c_rads.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/errors.hpp"

namespace colonflat {

std::string to_string(CRadsCategory category) {
  // Built by appending: GCC 12 warns (-Wrestrict, a false positive) on "C" + std::to_string.
  std::string name = "C";
  name += static_cast<char>('0' + static_cast<int>(category));
  return name;
}

std::string c_rads_meaning(CRadsCategory category) {
  switch (category) {
    case CRadsCategory::kC0:
      return "Inadequate study";
    case CRadsCategory::kC1:
      return "Normal colon or benign lesion";
    case CRadsCategory::kC2:
      return "Intermediate polyp or indeterminate finding";
    case CRadsCategory::kC3:
      return "Polyp, possibly advanced adenoma";
    case CRadsCategory::kC4:
      return "Colonic mass, likely malignant";
  }
  return {};
}

std::optional<CRadsCategory> c_rads_category(const CRadsFinding& finding) {
  if (finding.size_mm && (!std::isfinite(*finding.size_mm) || *finding.size_mm < 0))
    throw InvalidInputError("C-RADS: a finding's size must be a finite number of mm >= 0, not " +
                            std::to_string(*finding.size_mm));
  if (finding.mass) return CRadsCategory::kC4;
  if (!finding.size_mm) return std::nullopt;
  const double mm = *finding.size_mm;
  if (mm >= kMassMm) return CRadsCategory::kC4;
  if (mm >= kAdvancedMm) return CRadsCategory::kC3;
  if (mm >= kIntermediateMm) return CRadsCategory::kC2;
  return CRadsCategory::kC1;
}

CRadsExam c_rads_exam(const std::vector<CRadsFinding>& findings, double coverage) {
  if (!(coverage >= 0 && coverage <= 1))
    throw InvalidInputError("C-RADS: the share of the colon shown must be within [0, 1], not " +
                            std::to_string(coverage));
  CRadsExam exam;
  CRadsCategory worst = CRadsCategory::kC1;
  for (const CRadsFinding& f : findings) {
    const std::optional<CRadsCategory> c = c_rads_category(f);
    if (!c) ++exam.unmeasured;
    if (c == CRadsCategory::kC2) ++exam.intermediate;
    if (c) worst = std::max(worst, *c);
  }
  // Three or more intermediate polyps weigh as one advanced (C-RADS C3).
  if (exam.intermediate >= 3) worst = std::max(worst, CRadsCategory::kC3);
  exam.findings_category = worst;
  exam.inadequate = coverage < kAdequateCoverage;
  exam.category = exam.inadequate && worst < CRadsCategory::kC3 ? CRadsCategory::kC0 : worst;
  return exam;
}

}  // namespace colonflat
