#include "core/study/findings_sr.hpp"

#include <cstdio>

#include "core/common/errors.hpp"

namespace colonflat {

namespace {

constexpr const char* kSecondaryCaptureClass = "1.2.840.10008.5.1.4.1.1.7";

const SrCode kTitle{"18748-4", "LN", "Diagnostic Imaging Report"};
const SrCode kOverallAssessment{"112222", "DCM", "Colon Overall Assessment"};
const SrCode kCoverage{"COVERAGE", kColonflatScheme, "Colon shown by flattened images"};
const SrCode kFinding{"121071", "DCM", "Finding"};
const SrCode kTrackingId{"112039", "DCM", "Tracking Identifier"};
const SrCode kFindingSite{"363698007", "SCT", "Finding Site"};
const SrCode kLocation{"LOCATION", kColonflatScheme, "Location along the colon"};
const SrCode kDistanceFromAnus{"112233", "DCM", "Distance from anus"};
const SrCode kDiameter{"81827009", "SCT", "Diameter"};
const SrCode kFindingCategory{"CRADS", kColonflatScheme, "C-RADS category of finding"};
const SrCode kComment{"121106", "DCM", "Comment"};
// No standard concept says in which of an exam's positions a finding was seen: a private one.
const SrCode kPositions{"POSITIONS", kColonflatScheme, "Patient positions the finding is seen in"};
const SrCode kIllustration{"121080", "DCM", "Best illustration of finding"};
const SrCode kNotShown{"NOTSHOWN", kColonflatScheme, "Colon not shown"};
const SrCode kLength{"410668003", "SCT", "Length"};
const SrCode kMillimetre{"mm", "UCUM", "mm"};
const SrCode kPercent{"%", "UCUM", "%"};

SrItem finding_item(const ReportFinding& f, const FindingKeyImages* images) {
  SrItem item = SrItem::container(kFinding);
  auto& c = item.children;
  c.push_back(SrItem::text_item(
      kTrackingId,
      "finding " + std::to_string(f.number) + (f.id.empty() ? "" : " (annotation " + f.id + ")")));
  if (!f.label.empty()) c.push_back(SrItem::text_item(kFinding, f.label));
  if (const ColonRegionTerm* region = colon_region_term(f.anatomy))
    c.push_back(SrItem::code_item(kFindingSite, {region->sct_code, "SCT", region->name}));
  c.push_back(SrItem::text_item(kLocation, finding_location_text(f)));
  c.push_back(SrItem::num_item(kDistanceFromAnus, f.from_anal_verge_mm, kMillimetre));
  if (f.size_mm) c.push_back(SrItem::num_item(kDiameter, *f.size_mm, kMillimetre));
  if (f.category) c.push_back(SrItem::code_item(kFindingCategory, c_rads_code(*f.category)));
  if (!f.comment.empty()) c.push_back(SrItem::text_item(kComment, f.comment));
  if (const std::string positions = finding_positions_text(f); !positions.empty())
    c.push_back(SrItem::text_item(kPositions, positions));
  if (images) {
    c.push_back(SrItem::image_item(kIllustration, kSecondaryCaptureClass,
                                   images->series_instance_uid, images->flat_sop_instance_uid));
    c.push_back(SrItem::image_item(kIllustration, kSecondaryCaptureClass,
                                   images->series_instance_uid,
                                   images->endoluminal_sop_instance_uid));
  }
  return item;
}

std::string whole_mm(double mm) {
  char text[32];
  std::snprintf(text, sizeof text, "%.0f", mm);
  return text;
}

SrItem not_shown_item(const std::string& what, double start_mm, double length_mm) {
  return SrItem::container(
      kNotShown, {SrItem::text_item(kComment, what + ": " + whole_mm(length_mm) +
                                                  " mm not shown by the flattened images, review "
                                                  "in 2D"),
                  SrItem::num_item(kDistanceFromAnus, start_mm, kMillimetre),
                  SrItem::num_item(kLength, length_mm, kMillimetre)});
}

}  // namespace

SrCode c_rads_code(CRadsCategory category) {
  static const char* const kCodes[] = {"112240", "112241", "112242", "112243", "112244"};
  static const char* const kMeanings[] = {
      "C0 - Inadequate Study/Awaiting Prior Comparisons", "C1 - Normal Colon or Benign Lesion",
      "C2 - Intermediate Polyp or Indeterminate Finding", "C3 - Polyp, Possibly Advanced Adenoma",
      "C4 - Colonic Mass, Likely Malignant"};
  const int k = static_cast<int>(category);
  return {kCodes[k], "DCM", kMeanings[k]};
}

SrItem findings_sr_tree(const FindingsReport& report,
                        const std::vector<FindingKeyImages>& key_images) {
  if (!key_images.empty() && key_images.size() != report.findings.size())
    throw InvalidInputError("findings_sr_tree: " + std::to_string(key_images.size()) +
                            " key image sets for " + std::to_string(report.findings.size()) +
                            " findings");
  SrItem root = SrItem::container(kTitle);
  root.children.push_back(SrItem::code_item(kOverallAssessment, c_rads_code(report.exam.category)));
  root.children.push_back(SrItem::num_item(kCoverage, 100 * report.coverage, kPercent));
  for (size_t k = 0; k < report.findings.size(); ++k)
    root.children.push_back(
        finding_item(report.findings[k], key_images.empty() ? nullptr : &key_images[k]));
  for (const ColonGap& g : report.gaps)
    root.children.push_back(not_shown_item("Collapsed between segments " +
                                               std::to_string(g.after_id) + " and " +
                                               std::to_string(g.before_id),
                                           g.start_mm, g.length_mm()));
  for (const ColonSpan& s : report.unflattened)
    root.children.push_back(
        not_shown_item("Segment " + std::to_string(s.id) + " could not be flattened", s.start_mm,
                       s.end_mm - s.start_mm));
  return root;
}

std::vector<SrCodingScheme> findings_sr_schemes() {
  return {{kColonflatScheme, "colonflat private codes (see colonflat docs/ARCHITECTURE.md)"}};
}

}  // namespace colonflat
