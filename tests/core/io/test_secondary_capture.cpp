// Secondary Capture writing: the patient and study attributes come from the source series, the
// files are valid IODs (dicom3tools' dciodvfy) and read back with the same pixels.
#include <gtest/gtest.h>

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcuid.h>

#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "core/io/dicom_source.hpp"
#include "core/io/secondary_capture.hpp"
#include "tests/support/dciodvfy.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/volumes.hpp"

namespace colonflat {
namespace {

// A tiny CT series with a known patient and study, the source of the derived objects.
SourceStudyAttributes source_of_test_series(const testing::TempDir& tmp) {
  Volume v = testing::make_test_volume(8, 6, 3);
  v.metadata().patient_id = "TEST-0001";
  v.metadata().patient_name = "Doe^Jane";
  v.metadata().study_instance_uid = "1.2.826.0.1.3680043.10.543.7";
  write_dicom_series(v, tmp / "ct");
  return read_source_study_attributes(tmp / "ct", "1.2.826.0.1.3680043.10.543.7");
}

SecondaryCaptureImage gradient(int w, int h) {
  SecondaryCaptureImage image{w, h, std::vector<uint8_t>(size_t(w) * size_t(h) * 3)};
  for (size_t n = 0; n < image.rgb.size(); ++n) image.rgb[n] = uint8_t(n * 7);
  return image;
}

TEST(SecondaryCapture, CopiesThePatientAndStudyAndPassesDciodvfy) {
  testing::TempDir tmp;
  const SourceStudyAttributes source = source_of_test_series(tmp);
  EXPECT_EQ(source.patient_id, "TEST-0001");
  SecondaryCaptureInstance instance;
  instance.series_instance_uid = new_dicom_uid();
  instance.series_description = "colonflat conformal flattened colon (2 parts)";
  instance.instance_number = 2;
  instance.image_comments = "part 2 of 2";
  const SecondaryCaptureImage image = gradient(40, 24);
  const std::string sop = write_secondary_capture(image, source, instance, tmp / "sc.dcm");
  EXPECT_TRUE(valid_dicom_uid(sop));

  DcmFileFormat ff;
  ASSERT_TRUE(ff.loadFile((tmp / "sc.dcm").c_str()).good());
  DcmDataset& ds = *ff.getDataset();
  OFString value;
  const auto text = [&](const DcmTagKey& key) {
    value.clear();
    ds.findAndGetOFStringArray(key, value);
    return std::string(value.c_str());
  };
  EXPECT_EQ(text(DCM_SOPClassUID), UID_SecondaryCaptureImageStorage);
  EXPECT_EQ(text(DCM_SOPInstanceUID), sop);
  EXPECT_EQ(text(DCM_PatientID), "TEST-0001");
  EXPECT_EQ(text(DCM_PatientName), "Doe^Jane");
  EXPECT_EQ(text(DCM_StudyInstanceUID), "1.2.826.0.1.3680043.10.543.7");
  EXPECT_EQ(text(DCM_SeriesInstanceUID), instance.series_instance_uid);
  EXPECT_EQ(text(DCM_ImageType), "DERIVED\\SECONDARY");
  EXPECT_EQ(text(DCM_PhotometricInterpretation), "RGB");
  const Uint8* pixels = nullptr;
  unsigned long count = 0;
  ASSERT_TRUE(ds.findAndGetUint8Array(DCM_PixelData, pixels, &count).good());
  ASSERT_EQ(count, image.rgb.size());
  EXPECT_TRUE(std::equal(image.rgb.begin(), image.rgb.end(), pixels));

  if (!testing::dciodvfy_installed()) GTEST_SKIP() << "dciodvfy (dicom3tools) is not installed";
  std::string output;
  EXPECT_EQ(testing::dciodvfy_errors(tmp / "sc.dcm", &output), "") << output;
}

TEST(SecondaryCapture, RefusesBadImagesAndSourcesBeforeWriting) {
  testing::TempDir tmp;
  const SourceStudyAttributes source = source_of_test_series(tmp);
  SecondaryCaptureInstance instance;
  instance.series_instance_uid = new_dicom_uid();
  SecondaryCaptureImage wrong = gradient(4, 4);
  wrong.rgb.pop_back();
  EXPECT_THROW(write_secondary_capture(wrong, source, instance, tmp / "a.dcm"), InvalidInputError);
  EXPECT_THROW(write_secondary_capture(gradient(0, 4), source, instance, tmp / "a.dcm"),
               InvalidInputError);
  SourceStudyAttributes no_study = source;
  no_study.study_instance_uid.clear();
  EXPECT_THROW(write_secondary_capture(gradient(4, 4), no_study, instance, tmp / "a.dcm"),
               InvalidInputError);
  instance.series_instance_uid = "1.02.x";
  EXPECT_THROW(write_secondary_capture(gradient(4, 4), source, instance, tmp / "a.dcm"),
               InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(tmp / "a.dcm"));
  EXPECT_THROW(read_source_study_attributes(tmp / "ct", "1.2.3.4"), InvalidInputError);
}

}  // namespace
}  // namespace colonflat
