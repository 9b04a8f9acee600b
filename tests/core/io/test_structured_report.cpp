// The Comprehensive SR writer (core/io/structured_report.hpp): a small tree round-trips through
// DCMTK with the source's patient and study attributes and the caller's series; bad trees are
// refused before anything is written; the character set follows the text.
#include "core/io/structured_report.hpp"

#include <gtest/gtest.h>

// DCMTK wants its configuration header before any of its other headers.
#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>

#include <cmath>

#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "tests/support/dciodvfy.hpp"
#include "tests/support/sr_reader.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {

const SrCode kTitle{"18748-4", "LN", "Diagnostic Imaging Report"};
const SrCode kComment{"121106", "DCM", "Comment"};
const SrCode kMm{"mm", "UCUM", "mm"};

SourceStudyAttributes source() {
  SourceStudyAttributes s;
  s.patient_name = "Doe^Jane";
  s.patient_id = "ID42";
  s.patient_sex = "F";
  s.study_instance_uid = new_dicom_uid();
  s.accession_number = "ACC7";
  return s;
}

StructuredReportInstance instance() {
  StructuredReportInstance i;
  i.series_instance_uid = new_dicom_uid();
  i.series_description = "test report";
  return i;
}

std::string attribute(const std::filesystem::path& file, const DcmTagKey& key) {
  DcmFileFormat ff;
  EXPECT_TRUE(ff.loadFile(file.c_str()).good());
  OFString value;
  ff.getDataset()->findAndGetOFStringArray(key, value);
  return value.c_str();
}

TEST(StructuredReport, ATreeRoundTripsWithTheSourceStudyAndTheCallersSeries) {
  const SrItem root = SrItem::container(
      kTitle, {SrItem::text_item(kComment, "a comment"),
               SrItem::container({"121071", "DCM", "Finding"},
                                 {SrItem::num_item({"81827009", "SCT", "Diameter"}, 7.25, kMm)})});
  const SourceStudyAttributes s = source();
  const StructuredReportInstance i = instance();
  const testing::TempDir dir;
  const auto file = dir.path() / "sr.dcm";
  const std::string sop = write_structured_report(root, s, i, file);
  EXPECT_EQ(attribute(file, DCM_SOPInstanceUID), sop);
  EXPECT_EQ(attribute(file, DCM_SOPClassUID), "1.2.840.10008.5.1.4.1.1.88.33");
  EXPECT_EQ(attribute(file, DCM_Modality), "SR");
  EXPECT_EQ(attribute(file, DCM_StudyInstanceUID), s.study_instance_uid);
  EXPECT_EQ(attribute(file, DCM_SeriesInstanceUID), i.series_instance_uid);
  EXPECT_EQ(attribute(file, DCM_PatientID), "ID42");
  EXPECT_EQ(attribute(file, DCM_PatientName), "Doe^Jane");
  EXPECT_EQ(attribute(file, DCM_AccessionNumber), "ACC7");
  EXPECT_EQ(attribute(file, DCM_CompletionFlag), "COMPLETE");
  if (testing::dciodvfy_installed()) {
    std::string output;
    EXPECT_EQ(testing::dciodvfy_errors(file, &output), "") << output;
  }
  const testing::ReadSrItem read = testing::read_structured_report(file);
  ASSERT_EQ(read.children.size(), 2u);
  EXPECT_EQ(read.children[0].text, "a comment");
  ASSERT_EQ(read.children[1].children.size(), 1u);
  EXPECT_DOUBLE_EQ(*read.children[1].children[0].number, 7.25);
  EXPECT_EQ(read.children[1].children[0].unit, "mm");
}

TEST(StructuredReport, BadTreesAreRefusedBeforeWriting) {
  const testing::TempDir dir;
  const auto file = dir.path() / "bad.dcm";
  const auto refused = [&](const SrItem& root) {
    EXPECT_THROW(write_structured_report(root, source(), instance(), file), InvalidInputError);
    EXPECT_FALSE(std::filesystem::exists(file));
  };
  refused(SrItem::text_item(kComment, "not a container"));
  refused(SrItem::container(kTitle, {SrItem::text_item(kComment, "")}));
  refused(SrItem::container(kTitle, {SrItem::num_item(kComment, std::nan(""), kMm)}));
  refused(SrItem::container(kTitle, {SrItem::num_item(kComment, 1, {"mm", "", "mm"})}));
  refused(SrItem::container(kTitle, {SrItem::image_item(kComment, "1.2.3", "x", "1.2.4")}));
  refused(SrItem::container({"", "LN", "untitled"}));
  SourceStudyAttributes no_study = source();
  no_study.study_instance_uid.clear();
  EXPECT_THROW(write_structured_report(SrItem::container(kTitle), no_study, instance(), file),
               InvalidInputError);
}

TEST(StructuredReport, NonAsciiTextIsDeclaredUtf8WhereTheSourceAllows) {
  const SrItem root =
      SrItem::container(kTitle, {SrItem::text_item(kComment, "polype \xc3\xa9tal\xc3\xa9")});
  const testing::TempDir dir;
  const auto file = dir.path() / "utf8.dcm";
  write_structured_report(root, source(), instance(), file);
  EXPECT_EQ(attribute(file, DCM_SpecificCharacterSet), "ISO_IR 192");
  SourceStudyAttributes latin1 = source();
  latin1.specific_character_set = "ISO_IR 100";
  EXPECT_THROW(write_structured_report(root, latin1, instance(), dir.path() / "latin1.dcm"),
               InvalidInputError);
}

}  // namespace
}  // namespace colonflat
