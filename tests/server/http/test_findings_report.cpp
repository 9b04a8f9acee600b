// The export's report page: each finding named by its region and its distance from the anal
// verge, the anatomy's absence said, the gaps and unflattened segments stated.
#include "server/http/findings_report.hpp"

#include <gtest/gtest.h>

namespace colonflat::server {
namespace {

ColonAnatomy eight_regions() {
  ColonAnatomy a;
  for (size_t k = 0; k < 8; ++k) a.regions.push_back({ColonRegion(k), 100.0 * k, 100.0 * (k + 1)});
  return a;
}

AnnotationRecord record(const std::string& body) { return {"0123456789abcdef", "s", body, 0, 0}; }

TEST(FindingsReport, AFindingIsNamedByItsRegionAndItsCentimetresFromTheAnalVerge) {
  ColonLayout layout;
  layout.segments = {{1, true, 0, 300}, {2, false, 340, 800}};
  layout.gaps = {{1, 2, 300, 340, {}, {}}};
  const std::vector<AnnotationRecord> findings = {
      record(R"({"label": "polyp", "segment": 1, "u": 12.4, "v": 280.2, "colon_mm": 281,
                 "size": {"mm": 7.6}, "author": "dr a"})"),
      record(R"({"label": "fold", "segment": 1, "u": 1, "v": 2, "colon_mm": 350})"),
      record("not json")};
  const auto lines = findings_lines(findings, layout, eight_regions());
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "colonflat findings: 3");
  EXPECT_EQ(
      lines[1],
      "1. polyp, 8 mm, descending, 28 cm from the anal verge (segment 1, flat u 12, v 280 mm), "
      "by dr a");
  EXPECT_EQ(lines[2],
            "2. fold, splenic flexure, 35 cm from the anal verge (segment 1, flat u 1, "
            "v 2 mm)");
  EXPECT_EQ(lines[3], "Collapsed between segments 1 and 2: 40 mm not visible, review in 2D");
  EXPECT_EQ(lines[4], "Segment 2 (460 mm) could not be flattened: review in 2D");
}

TEST(FindingsReport, AnUndecidedAnatomyLeavesTheRegionOutAndSaysWhy) {
  ColonAnatomy undecided;
  undecided.undecided = "colon anatomy: not a whole colon";
  const auto lines =
      findings_lines({record(R"({"label": "polyp", "colon_mm": 120})")}, {}, undecided);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1], "1. polyp, 12 cm from the anal verge");
  EXPECT_NE(lines[2].find("not a whole colon"), std::string::npos) << lines[2];
  EXPECT_EQ(findings_lines({}, {}, eight_regions())[1], "No findings were marked.");
}

}  // namespace
}  // namespace colonflat::server
