// The findings report as a DICOM Comprehensive SR (core/study/findings_sr.hpp through
// core/io/structured_report.hpp): a fabricated report of three findings, a gap and an unflattened
// segment is written, validated with dciodvfy (no errors), and read back with DCMTK: every
// finding's numbers, codes, comment, verdict in the other position and key image references are
// the report's.
#include "core/study/findings_sr.hpp"

#include <gtest/gtest.h>

#include <iostream>

#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "tests/support/dciodvfy.hpp"
#include "tests/support/sr_reader.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
using nlohmann::json;
using testing::ReadSrItem;

ColonLayout layout_with_gap() {
  ColonLayout layout;
  layout.segments = {{1, true, 0, 900}, {2, false, 960, 1100}, {3, true, 1130, 1500}};
  ColonGap a, b;
  a.after_id = 1, a.before_id = 2, a.start_mm = 900, a.end_mm = 960;
  a.from_lps = a.to_lps = b.from_lps = b.to_lps = Eigen::Vector3d::Zero();
  b.after_id = 2, b.before_id = 3, b.start_mm = 1100, b.end_mm = 1130;
  layout.gaps = {a, b};
  layout.length_mm = 1500;
  layout.flattened_mm = 1270;
  return layout;
}

json finding(const std::string& id, int segment, double colon_mm) {
  return {{"id", id},         {"segment", segment},   {"u", 20.0},
          {"v", 100.0},       {"colon_mm", colon_mm}, {"point_lps", {10.0, 20.0, 30.0}},
          {"label", "polyp"}, {"author", "reader"}};
}

FindingsReport fabricated_report() {
  json sized = finding("0123456789abcdef", 1, 230.4);
  sized["size"] = {{"mm", 8.25}};
  sized["comment"] = "sessile, 2 o'clock";
  sized["anatomy"] = "sigmoid";
  sized["from_anal_verge_mm"] = 241.5;
  // Looked for in the exam's other position: seen there (the first), not seen (the second); the
  // mass was not compared.
  sized["position"] = "supine";
  sized["other_position"] = {{"series", "3123456789abcdef"}, {"position", "prone"}, {"seen", true}};
  json unmeasured = finding("1123456789abcdef", 1, 612.0);
  unmeasured["position"] = "supine";
  unmeasured["other_position"] = {
      {"series", "3123456789abcdef"}, {"position", "prone"}, {"seen", false}};
  json mass = finding("2123456789abcdef", 3, 1304.75);
  mass["size"] = {{"mm", 35.5}};
  mass["mass"] = true;
  return findings_report({sized, unmeasured, mass}, layout_with_gap(), {});
}

std::vector<FindingKeyImages> fabricated_key_images(size_t n) {
  std::vector<FindingKeyImages> keys;
  const std::string series = new_dicom_uid();
  for (size_t k = 0; k < n; ++k) keys.push_back({series, new_dicom_uid(), new_dicom_uid()});
  return keys;
}

ReadSrItem written_and_read(const FindingsReport& report, const std::vector<FindingKeyImages>& keys,
                            const std::filesystem::path& file) {
  SourceStudyAttributes source;
  source.patient_name = "Test^Patient";
  source.patient_id = "P123";
  source.study_instance_uid = new_dicom_uid();
  StructuredReportInstance instance;
  instance.series_instance_uid = new_dicom_uid();
  instance.series_description = "colonflat findings report (SR)";
  instance.private_schemes = findings_sr_schemes();
  EXPECT_TRUE(valid_dicom_uid(
      write_structured_report(findings_sr_tree(report, keys), source, instance, file)));
  if (testing::dciodvfy_installed()) {
    std::string output;
    EXPECT_EQ(testing::dciodvfy_errors(file, &output), "") << output;
    std::cout << "dciodvfy " << file.filename() << ":\n" << output;
  }
  return testing::read_structured_report(file);
}

TEST(FindingsSr, PassesDciodvfyAndReadsBackAsTheReport) {
  const FindingsReport report = fabricated_report();
  ASSERT_EQ(report.exam.category, CRadsCategory::kC4);
  const auto keys = fabricated_key_images(report.findings.size());
  const testing::TempDir dir;
  const ReadSrItem root = written_and_read(report, keys, dir.path() / "sr.dcm");
  EXPECT_EQ(root.value_type, "CONTAINER");
  EXPECT_EQ(root.concept_code, "18748-4");
  const ReadSrItem* exam = root.one("112222", "DCM");
  ASSERT_TRUE(exam);
  EXPECT_EQ(exam->code, "112244");  // C4: a colonic mass
  const ReadSrItem* coverage = root.one("COVERAGE", kColonflatScheme);
  ASSERT_TRUE(coverage && coverage->number);
  EXPECT_NEAR(*coverage->number, 100.0 * 1270 / 1500, 1e-6);
  EXPECT_EQ(coverage->unit, "%");

  const auto findings = root.all("121071", "DCM");
  ASSERT_EQ(findings.size(), report.findings.size());
  for (size_t k = 0; k < findings.size(); ++k) {
    const ReadSrItem& f = *findings[k];
    const ReportFinding& truth = report.findings[k];
    SCOPED_TRACE("finding " + std::to_string(k + 1));
    const ReadSrItem* distance = f.one("112233", "DCM");
    ASSERT_TRUE(distance && distance->number);
    EXPECT_NEAR(*distance->number, truth.from_anal_verge_mm, 1e-9);
    EXPECT_EQ(distance->unit, "mm");
    const ReadSrItem* size = f.one("81827009", "SCT");
    EXPECT_EQ(size != nullptr, truth.size_mm.has_value());
    if (size) {
      ASSERT_TRUE(size->number);
      EXPECT_NEAR(*size->number, *truth.size_mm, 1e-9);
      EXPECT_EQ(size->unit, "mm");
    }
    const ReadSrItem* category = f.one("CRADS", kColonflatScheme);
    EXPECT_EQ(category != nullptr, truth.category.has_value());
    if (category) {
      EXPECT_EQ(category->code, c_rads_code(*truth.category).value);
    }
    const ReadSrItem* tracking = f.one("112039", "DCM");
    ASSERT_TRUE(tracking);
    EXPECT_NE(tracking->text.find(truth.id), std::string::npos) << tracking->text;
    const ReadSrItem* location = f.one("LOCATION", kColonflatScheme);
    ASSERT_TRUE(location);
    EXPECT_EQ(location->text, finding_location_text(truth));
    const auto images = f.all("121080", "DCM");
    ASSERT_EQ(images.size(), 2u);
    EXPECT_EQ(images[0]->image_sop_instance_uid, keys[k].flat_sop_instance_uid);
    EXPECT_EQ(images[1]->image_sop_instance_uid, keys[k].endoluminal_sop_instance_uid);
  }
  // The first finding's region as SNOMED CT, its comment; the others have neither.
  const ReadSrItem* site = findings[0]->one("363698007", "SCT");
  ASSERT_TRUE(site);
  EXPECT_EQ(site->code, "60184004");  // sigmoid colon
  EXPECT_FALSE(findings[1]->one("363698007", "SCT"));
  ASSERT_TRUE(findings[0]->one("121106", "DCM"));
  EXPECT_EQ(findings[0]->one("121106", "DCM")->text, "sessile, 2 o'clock");
  EXPECT_FALSE(findings[1]->one("121106", "DCM"));
  EXPECT_EQ(findings[2]->one("CRADS", kColonflatScheme)->code, "112244");
  // The verdict in the other position, as a private TEXT item under its finding.
  ASSERT_TRUE(findings[0]->one("POSITIONS", kColonflatScheme));
  EXPECT_EQ(findings[0]->one("POSITIONS", kColonflatScheme)->text, "seen on supine and prone");
  ASSERT_TRUE(findings[1]->one("POSITIONS", kColonflatScheme));
  EXPECT_EQ(findings[1]->one("POSITIONS", kColonflatScheme)->text, "supine only: not seen prone");
  EXPECT_FALSE(findings[2]->one("POSITIONS", kColonflatScheme));

  // Both gaps and the unflattened segment are stated with where they start and their length.
  const auto not_shown = root.all("NOTSHOWN", kColonflatScheme);
  ASSERT_EQ(not_shown.size(), 3u);
  EXPECT_NEAR(*not_shown[0]->one("410668003", "SCT")->number, 60, 1e-9);
  EXPECT_NEAR(*not_shown[1]->one("410668003", "SCT")->number, 30, 1e-9);
  EXPECT_NEAR(*not_shown[2]->one("112233", "DCM")->number, 960, 1e-9);
  EXPECT_NEAR(*not_shown[2]->one("410668003", "SCT")->number, 140, 1e-9);
}

TEST(FindingsSr, AnExamWithoutFindingsOrKeyImagesIsStillAValidReport) {
  const FindingsReport report = findings_report({}, layout_with_gap(), {});
  const testing::TempDir dir;
  const ReadSrItem root = written_and_read(report, {}, dir.path() / "empty.dcm");
  EXPECT_TRUE(root.all("121071", "DCM").empty());
  ASSERT_TRUE(root.one("112222", "DCM"));
  EXPECT_EQ(root.one("112222", "DCM")->code, "112240");  // C0: 85% shown, under 90%
}

TEST(FindingsSr, KeyImagesMustMatchTheFindings) {
  EXPECT_THROW(findings_sr_tree(fabricated_report(), fabricated_key_images(1)), InvalidInputError);
}

}  // namespace
}  // namespace colonflat
