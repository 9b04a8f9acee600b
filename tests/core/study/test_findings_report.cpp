// The typed findings report (core/study/findings_report.hpp) from annotation objects as the API
// stores them, on a fabricated colon of two segments and one gap: every field read back, the
// C-RADS categories, the gaps kept, and bad annotations refused by name.
#include "core/study/findings_report.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "core/common/errors.hpp"

namespace colonflat {
namespace {
using nlohmann::json;

// Segment 1 at 0-600 mm, a 100 mm gap, segment 2 (not flattened) at 700-1000 mm.
ColonLayout two_segments() {
  ColonLayout layout;
  layout.segments = {{1, true, 0, 600}, {2, false, 700, 1000}};
  ColonGap gap;
  gap.after_id = 1;
  gap.before_id = 2;
  gap.start_mm = 600;
  gap.end_mm = 700;
  gap.from_lps = gap.to_lps = Eigen::Vector3d::Zero();
  layout.gaps = {gap};
  layout.length_mm = 1000;
  layout.flattened_mm = 600;
  return layout;
}

json annotation(const std::string& id, double colon_mm) {
  return {{"id", id},         {"segment", 1},         {"u", 12.5},
          {"v", 300.0},       {"colon_mm", colon_mm}, {"point_lps", {1.0, -2.0, 3.5}},
          {"label", "polyp"}, {"author", "dr a"}};
}

// Eight regions of 100 mm each, rectum first.
ColonAnatomy eight_regions() {
  ColonAnatomy a;
  for (size_t k = 0; k < 8; ++k) a.regions.push_back({ColonRegion(k), 100.0 * k, 100.0 * (k + 1)});
  return a;
}

// A finding saved before the regions were named gets the region at its place along the colon;
// a colon whose regions could not be named says so on the page.
TEST(FindingsReport, AFindingWithoutItsRegionGetsTheRegionAtItsPlace) {
  const FindingsReport r =
      findings_report({annotation("a1", 423.0)}, two_segments(), eight_regions());
  EXPECT_EQ(r.findings[0].anatomy, "transverse");
  EXPECT_EQ(finding_location_text(r.findings[0]),
            "42.3 cm from the anal verge, transverse colon (segment 1)");
  ColonAnatomy undecided;
  undecided.undecided = "colon anatomy: not a whole colon";
  const auto lines =
      findings_report_lines(findings_report({annotation("a1", 423.0)}, two_segments(), undecided));
  EXPECT_EQ(lines[1].find("transverse"), std::string::npos) << lines[1];
  EXPECT_TRUE(std::any_of(lines.begin(), lines.end(), [](const std::string& l) {
    return l.find("could not be named: colon anatomy: not a whole colon") != std::string::npos;
  }));
}

TEST(FindingsReport, FindingsCarryTheirFieldsAndCategories) {
  json sized = annotation("a1", 423.0);
  sized["size"] = {{"mm", 8.2}, {"kind", "straight_3d"}};
  sized["comment"] = "sessile, smooth";
  json mapped = annotation("a2", 150.0);
  mapped["anatomy"] = "sigmoid";
  mapped["from_anal_verge_mm"] = 180.0;
  const FindingsReport r = findings_report({sized, mapped}, two_segments(), {});
  ASSERT_EQ(r.findings.size(), 2u);
  const ReportFinding& a = r.findings[0];
  EXPECT_EQ(a.number, 1);
  EXPECT_EQ(a.id, "a1");
  EXPECT_EQ(a.label, "polyp");
  EXPECT_EQ(a.comment, "sessile, smooth");
  EXPECT_EQ(a.author, "dr a");
  EXPECT_EQ(a.segment_id, 1);
  EXPECT_EQ(a.anatomy, "");
  EXPECT_DOUBLE_EQ(a.from_anal_verge_mm, 423.0);  // colon_mm when no anatomy distance is given
  ASSERT_TRUE(a.size_mm);
  EXPECT_DOUBLE_EQ(*a.size_mm, 8.2);
  EXPECT_EQ(a.category, CRadsCategory::kC2);
  EXPECT_DOUBLE_EQ(a.point_lps.z(), 3.5);
  EXPECT_DOUBLE_EQ(a.u_mm, 12.5);
  EXPECT_EQ(finding_location_text(a), "42.3 cm from the anal verge (segment 1)");
  const ReportFinding& b = r.findings[1];
  EXPECT_EQ(b.anatomy, "sigmoid");
  EXPECT_DOUBLE_EQ(b.from_anal_verge_mm, 180.0);
  EXPECT_FALSE(b.size_mm);
  EXPECT_EQ(b.category, std::nullopt);
  EXPECT_EQ(finding_location_text(b), "18.0 cm from the anal verge, sigmoid colon (segment 1)");
  EXPECT_EQ(r.exam.unmeasured, 1);
}

TEST(FindingsReport, GapsAndUnflattenedSegmentsAreKeptAndLowCoverageIsC0) {
  json big = annotation("a1", 100.0);
  big["size"] = {{"mm", 12.0}};
  const FindingsReport none = findings_report({}, two_segments(), {});
  ASSERT_EQ(none.gaps.size(), 1u);
  EXPECT_DOUBLE_EQ(none.gaps[0].length_mm(), 100);
  ASSERT_EQ(none.unflattened.size(), 1u);
  EXPECT_EQ(none.unflattened[0].id, 2);
  EXPECT_DOUBLE_EQ(none.coverage, 0.6);
  EXPECT_TRUE(none.exam.inadequate);
  EXPECT_EQ(none.exam.category, CRadsCategory::kC0);
  // A 12 mm polyp goes to colonoscopy anyway: C3 even though the exam is inadequate.
  EXPECT_EQ(findings_report({big}, two_segments(), {}).exam.category, CRadsCategory::kC3);
}

TEST(FindingsReport, TheTextPageStatesEveryFindingTheExamAndTheGaps) {
  json sized = annotation("a1", 423.0);
  sized["size"] = {{"mm", 8.2}};
  sized["comment"] = "check";
  const auto lines = findings_report_lines(findings_report({sized}, two_segments(), {}));
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "colonflat findings: 1");
  EXPECT_EQ(lines[1],
            "1. polyp: 42.3 cm from the anal verge (segment 1), size 8.2 mm, C-RADS C2, by dr a. "
            "Comment: check");
  EXPECT_EQ(lines[2].rfind("Exam: C-RADS C0 (Inadequate study): the images show 60%", 0), 0u)
      << lines[2];
  EXPECT_EQ(lines[3], "Collapsed between segments 1 and 2: 100 mm not visible, review in 2D");
  EXPECT_EQ(lines[4], "Segment 2 (300 mm) could not be flattened: review in 2D");
}

// The same finding looked for in the exam's other position: seen there, not seen there, or not
// looked for; the page says which in the words issue 16 asks for, and says nothing when not.
json compared(const std::string& id, const json& seen) {
  json a = annotation(id, 423.0);
  a["position"] = "supine";
  if (!seen.is_null())
    a["other_position"] = {{"series", "0123456789abcdef"}, {"position", "prone"}, {"seen", seen}};
  return a;
}

TEST(FindingsReport, TheVerdictInTheOtherPositionIsStated) {
  const FindingsReport r = findings_report(
      {compared("a1", true), compared("a2", false), compared("a3", nullptr)}, two_segments(), {});
  ASSERT_EQ(r.findings.size(), 3u);
  EXPECT_EQ(r.findings[0].position, "supine");
  ASSERT_TRUE(r.findings[0].other_position);
  EXPECT_EQ(r.findings[0].other_position->series, "0123456789abcdef");
  EXPECT_EQ(r.findings[0].other_position->position, "prone");
  EXPECT_TRUE(r.findings[0].other_position->seen);
  EXPECT_FALSE(r.findings[1].other_position->seen);
  EXPECT_FALSE(r.findings[2].other_position);
  EXPECT_EQ(finding_positions_text(r.findings[0]), "seen on supine and prone");
  EXPECT_EQ(finding_positions_text(r.findings[1]), "supine only: not seen prone");
  EXPECT_EQ(finding_positions_text(r.findings[2]), "");
  const auto lines = findings_report_lines(r);
  EXPECT_EQ(lines[1],
            "1. polyp: 42.3 cm from the anal verge (segment 1), not measured, C-RADS none "
            "(unmeasured), seen on supine and prone, by dr a");
  EXPECT_NE(lines[2].find(", supine only: not seen prone, by dr a"), std::string::npos) << lines[2];
  EXPECT_EQ(lines[3].find("seen"), std::string::npos) << lines[3];
  // Series without PatientPosition: the verdict still stands, in neutral words.
  json unknown = compared("a4", false);
  unknown.erase("position");
  unknown["other_position"].erase("position");
  EXPECT_EQ(finding_positions_text(findings_report({unknown}, two_segments(), {}).findings[0]),
            "this series only: not seen the other series");
}

TEST(FindingsReport, BadAnnotationsAreRefusedByNameAndField) {
  json no_segment = annotation("a7", 10.0);
  no_segment.erase("segment");
  json bad_size = annotation("a8", 10.0);
  bad_size["size"] = {{"mm", "large"}};
  json unknown_segment = annotation("a9", 10.0);
  unknown_segment["segment"] = 5;
  const auto message = [](const json& a) {
    try {
      findings_report({a}, two_segments(), {});
    } catch (const InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(no_segment).find("annotation 1 (a7): 'segment'"), std::string::npos)
      << message(no_segment);
  EXPECT_NE(message(bad_size).find("'size.mm' must be a number"), std::string::npos);
  EXPECT_THROW(findings_report({unknown_segment}, two_segments(), {}), InvalidInputError);
  json bad_verdict = compared("a10", "yes");
  EXPECT_NE(message(bad_verdict).find("'other_position.seen' must be true or false"),
            std::string::npos)
      << message(bad_verdict);
  EXPECT_THROW(findings_report({json::array()}, two_segments(), {}), InvalidInputError);
}

}  // namespace
}  // namespace colonflat
