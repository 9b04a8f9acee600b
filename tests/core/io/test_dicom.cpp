// DICOM series reader and writer: round trips, and one test per class of bad input.
#include <gtest/gtest.h>

// DCMTK wants its configuration header before any of its other headers.
#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcdicdir.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcmetinf.h>
#include <dcmtk/dcmdata/dcrleerg.h>
#include <dcmtk/dcmdata/dcuid.h>
#include <dcmtk/dcmjpls/djencode.h>
#include <dcmtk/dcmjpls/djrparam.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/volumes.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using testing::make_test_volume;
using testing::TempDir;

// ---------------------------------------------------------------- helpers

/// The file holding slice k of a series written with shuffle_seed 0.
fs::path slice_file(const fs::path& dir, int64_t k) {
  char name[32];
  std::snprintf(name, sizeof name, "IM%05lld.dcm", static_cast<long long>(k + 1));
  return dir / name;
}

std::vector<fs::path> files_by_name(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

/// Loads `file` completely, lets `edit` change its dataset and saves it in place.
void edit_file(const fs::path& file, const std::function<void(DcmDataset&)>& edit,
               E_TransferSyntax xfer = EXS_LittleEndianExplicit) {
  DcmFileFormat ff;
  ASSERT_TRUE(ff.loadFile(file.c_str()).good()) << file;
  ASSERT_TRUE(ff.loadAllDataIntoMemory().good());
  edit(*ff.getDataset());
  ASSERT_TRUE(ff.saveFile(file.c_str(), xfer).good()) << file;
}

void edit_all(const fs::path& dir, const std::function<void(DcmDataset&, int64_t k)>& edit) {
  const std::vector<fs::path> files = files_by_name(dir);
  for (size_t k = 0; k < files.size(); ++k)
    edit_file(files[k], [&](DcmDataset& ds) { edit(ds, static_cast<int64_t>(k)); });
}

/// A value from the dataset, or from the meta header for group 0002.
std::string read_string(const fs::path& file, const DcmTagKey& key) {
  DcmFileFormat ff;
  EXPECT_TRUE(ff.loadFile(file.c_str()).good());
  DcmItem* item =
      key.getGroup() == 0x0002 ? static_cast<DcmItem*>(ff.getMetaInfo()) : ff.getDataset();
  OFString value;
  item->findAndGetOFStringArray(key, value);
  return value.c_str();
}

Eigen::Vector3d read_ipp(DcmDataset& ds) {
  Eigen::Vector3d p;
  for (int a = 0; a < 3; ++a)
    EXPECT_TRUE(ds.findAndGetFloat64(DCM_ImagePositionPatient, p[a], a).good());
  return p;
}

void put_ipp(DcmDataset& ds, const Eigen::Vector3d& p) {
  char text[128];
  std::snprintf(text, sizeof text, "%.6f\\%.6f\\%.6f", p[0], p[1], p[2]);
  ASSERT_TRUE(ds.putAndInsertString(DCM_ImagePositionPatient, text).good());
}

/// The message of the colonflat::Error that `fn` throws ("" if it throws none).
std::string error_message(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& needle) {
  return text.find(needle) != std::string::npos;
}

void expect_same_volume(const Volume& expected, const Volume& actual) {
  EXPECT_TRUE(expected.geometry().approx_equal(actual.geometry()));
  EXPECT_TRUE(expected.geometry().direction.isApprox(actual.geometry().direction, 1e-6));
  ASSERT_EQ(expected.voxels().size(), actual.voxels().size());
  EXPECT_TRUE(
      std::equal(expected.voxels().begin(), expected.voxels().end(), actual.voxels().begin()));
}

/// A valid 6-slice series in `dir`, the starting point of the bad-input tests.
Volume write_valid(const fs::path& dir, int64_t slices = 6) {
  Volume v = make_test_volume(7, 5, slices);
  write_dicom_series(v, dir);
  return v;
}

// ---------------------------------------------------------------- round trips

TEST(DicomRoundTrip, UnsignedPixelsKeepVoxelsAndGeometry) {
  TempDir tmp;
  const Volume v = make_test_volume();
  write_dicom_series(v, tmp / "s");
  EXPECT_EQ(read_string(slice_file(tmp / "s", 0), DCM_PixelRepresentation), "0");
  EXPECT_EQ(read_string(slice_file(tmp / "s", 0), DCM_RescaleIntercept), "-1024");
  const Volume r = read_dicom_series(tmp / "s");
  expect_same_volume(v, r);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(DicomRoundTrip, SignedPixelsKeepVoxelsAndGeometry) {
  TempDir tmp;
  Volume v = make_test_volume();
  v.at(0, 0, 0) = -3000;  // below what the unsigned form with intercept -1024 can hold
  v.at(1, 0, 0) = 32767;
  write_dicom_series(v, tmp / "s", {.unsigned_pixels = false});
  EXPECT_EQ(read_string(slice_file(tmp / "s", 0), DCM_PixelRepresentation), "1");
  expect_same_volume(v, read_dicom_series(tmp / "s"));
}

TEST(DicomRoundTrip, ObliqueAndAxialDirectionsSurvive) {
  TempDir tmp;
  const Volume oblique = make_test_volume(4, 3, 3);
  ASSERT_FALSE(oblique.geometry().direction.isIdentity(1e-3));
  write_dicom_series(oblique, tmp / "oblique");
  expect_same_volume(oblique, read_dicom_series(tmp / "oblique"));

  VolumeGeometry g = oblique.geometry();
  g.direction.setIdentity();
  g.spacing = {0.68359375, 0.68359375, 2.5};
  const Volume axial(g, std::vector<int16_t>(oblique.voxels().begin(), oblique.voxels().end()));
  write_dicom_series(axial, tmp / "axial");
  expect_same_volume(axial, read_dicom_series(tmp / "axial"));
}

/// DICOM stacks are right-handed (normal = row x column), so a left-handed volume comes back with
/// k reversed: the same voxels at the same LPS points.
TEST(DicomRoundTrip, LeftHandedVolumeKeepsItsWorldGeometry) {
  TempDir tmp;
  const Volume base = make_test_volume(4, 3, 5);
  VolumeGeometry g = base.geometry();
  g.direction.col(2) *= -1.0;
  const Volume v(g, std::vector<int16_t>(base.voxels().begin(), base.voxels().end()));
  write_dicom_series(v, tmp / "s");
  const Volume r = read_dicom_series(tmp / "s");
  EXPECT_GT(r.geometry().direction.determinant(), 0.0);
  for (int64_t k = 0; k < 5; ++k)
    for (int64_t j = 0; j < 3; ++j)
      for (int64_t i = 0; i < 4; ++i) {
        const Eigen::Vector3d ijk{static_cast<double>(i), static_cast<double>(j),
                                  static_cast<double>(k)};
        const Eigen::Vector3d mirrored{static_cast<double>(i), static_cast<double>(j),
                                       static_cast<double>(4 - k)};
        ASSERT_EQ(r.at(i, j, 4 - k), v.at(i, j, k));
        ASSERT_LT((r.geometry().index_to_lps(mirrored) - g.index_to_lps(ijk)).norm(), 1e-3);
      }
}

TEST(DicomRoundTrip, ShuffledFileNamesStillSortByPosition) {
  TempDir tmp;
  const Volume v = make_test_volume(7, 5, 12);
  write_dicom_series(v, tmp / "s", {.shuffle_seed = 1234});
  // The names and InstanceNumbers really are out of slice order.
  std::vector<double> along_normal;
  std::vector<int> instance;
  const Eigen::Vector3d n = v.geometry().direction.col(2);
  for (const fs::path& f : files_by_name(tmp / "s")) {
    DcmFileFormat ff;
    ASSERT_TRUE(ff.loadFile(f.c_str()).good());
    along_normal.push_back(read_ipp(*ff.getDataset()).dot(n));
    instance.push_back(std::stoi(read_string(f, DCM_InstanceNumber)));
  }
  ASSERT_EQ(along_normal.size(), 12u);
  EXPECT_FALSE(std::is_sorted(along_normal.begin(), along_normal.end()));
  EXPECT_FALSE(std::is_sorted(along_normal.rbegin(), along_normal.rend()));
  std::vector<std::pair<double, int>> by_position;
  for (size_t f = 0; f < instance.size(); ++f)
    by_position.emplace_back(along_normal[f], instance[f]);
  std::sort(by_position.begin(), by_position.end());
  EXPECT_FALSE(std::is_sorted(by_position.begin(), by_position.end(),
                              [](auto& a, auto& b) { return a.second < b.second; }));
  expect_same_volume(v, read_dicom_series(tmp / "s"));
}

TEST(DicomRoundTrip, ReversedFileNamesStillSortByPosition) {
  TempDir tmp;
  const Volume v = make_test_volume(7, 5, 5);
  write_dicom_series(v, tmp / "s");
  const std::vector<fs::path> files = files_by_name(tmp / "s");
  for (size_t f = 0; f < files.size(); ++f)
    fs::rename(files[f], tmp / "s" / ("tmp" + std::to_string(f)));
  for (size_t f = 0; f < files.size(); ++f)
    fs::rename(tmp / "s" / ("tmp" + std::to_string(f)), files[files.size() - 1 - f]);
  expect_same_volume(v, read_dicom_series(tmp / "s"));
}

TEST(DicomRoundTrip, MetadataSurvives) {
  TempDir tmp;
  Volume v = make_test_volume(3, 3, 2);
  v.metadata().patient_name = "Doe^Jane";
  v.metadata().study_description = "CT colonography";
  write_dicom_series(v, tmp / "s");
  const StudyMetadata m = read_dicom_series(tmp / "s").metadata();
  EXPECT_EQ(m.patient_id, "TEST0001");
  EXPECT_EQ(m.patient_name, "Doe^Jane");
  EXPECT_EQ(m.study_instance_uid, v.metadata().study_instance_uid);
  EXPECT_EQ(m.series_instance_uid, v.metadata().series_instance_uid);
  EXPECT_EQ(m.frame_of_reference_uid, v.metadata().frame_of_reference_uid);
  EXPECT_EQ(m.modality, "CT");
  EXPECT_EQ(m.study_description, "CT colonography");
  EXPECT_EQ(m.series_description, "test volume");
}

TEST(DicomRoundTrip, NonAsciiNamesAreStoredAsUtf8) {
  TempDir tmp;
  Volume v = make_test_volume(3, 3, 2);
  v.metadata().patient_name = "M\xc3\xbcller^Hans";
  write_dicom_series(v, tmp / "s");
  EXPECT_EQ(read_string(slice_file(tmp / "s", 0), DCM_SpecificCharacterSet), "ISO_IR 192");
  EXPECT_EQ(read_dicom_series(tmp / "s").metadata().patient_name, "M\xc3\xbcller^Hans");
}

TEST(DicomRoundTrip, MissingUidsAreGenerated) {
  TempDir tmp;
  Volume v = make_test_volume(3, 3, 2);
  v.metadata() = StudyMetadata{};
  write_dicom_series(v, tmp / "s");
  const StudyMetadata m = read_dicom_series(tmp / "s").metadata();
  EXPECT_FALSE(m.study_instance_uid.empty());
  EXPECT_FALSE(m.series_instance_uid.empty());
  EXPECT_FALSE(m.frame_of_reference_uid.empty());
  EXPECT_NE(m.study_instance_uid, m.series_instance_uid);
}

TEST(DicomRoundTrip, RleAndJpegLsCompressedSeriesAreDecoded) {
  DcmRLEEncoderRegistration::registerCodecs();
  DJLSEncoderRegistration::registerCodecs();
  TempDir tmp;
  const Volume v = make_test_volume(16, 9, 3);
  write_dicom_series(v, tmp / "rle");
  write_dicom_series(v, tmp / "jls");
  const DJLSRepresentationParameter lossless(0, OFTrue);
  for (const fs::path& f : files_by_name(tmp / "rle"))
    edit_file(
        f,
        [](DcmDataset& ds) {
          ASSERT_TRUE(ds.chooseRepresentation(EXS_RLELossless, nullptr).good());
        },
        EXS_RLELossless);
  for (const fs::path& f : files_by_name(tmp / "jls"))
    edit_file(
        f,
        [&](DcmDataset& ds) {
          ASSERT_TRUE(ds.chooseRepresentation(EXS_JPEGLSLossless, &lossless).good());
        },
        EXS_JPEGLSLossless);
  EXPECT_EQ(read_string(slice_file(tmp / "rle", 0), DCM_TransferSyntaxUID),
            UID_RLELosslessTransferSyntax);
  EXPECT_EQ(read_string(slice_file(tmp / "jls", 0), DCM_TransferSyntaxUID),
            UID_JPEGLSLosslessTransferSyntax);
  expect_same_volume(v, read_dicom_series(tmp / "rle"));
  expect_same_volume(v, read_dicom_series(tmp / "jls"));
  DcmRLEEncoderRegistration::cleanup();
  DJLSEncoderRegistration::cleanup();
}

// ---------------------------------------------------------------- pixel encodings

/// Rewrites each slice's pixels as `words` computed from the voxel index, with `attrs` applied.
void rewrite_pixels(const fs::path& dir, const Volume& v,
                    const std::function<Uint16(int64_t, int64_t, int64_t)>& word,
                    const std::function<void(DcmDataset&)>& attrs, bool eight_bit = false) {
  const int64_t ni = v.dims()[0], nj = v.dims()[1];
  for (int64_t k = 0; k < v.dims()[2]; ++k)
    edit_file(slice_file(dir, k), [&](DcmDataset& ds) {
      attrs(ds);
      std::vector<Uint16> words;
      std::vector<Uint8> bytes;
      for (int64_t j = 0; j < nj; ++j)
        for (int64_t i = 0; i < ni; ++i) {
          words.push_back(word(i, j, k));
          bytes.push_back(static_cast<Uint8>(word(i, j, k)));
        }
      if (bytes.size() % 2) bytes.push_back(0);
      if (eight_bit)
        ASSERT_TRUE(ds.putAndInsertUint8Array(DCM_PixelData, bytes.data(), bytes.size()).good());
      else
        ASSERT_TRUE(ds.putAndInsertUint16Array(DCM_PixelData, words.data(), words.size()).good());
    });
}

TEST(DicomPixels, SignedTwelveBitsWithGarbageHighBitsAndSlopeTwo) {
  TempDir tmp;
  const Volume v = write_valid(tmp / "s");
  auto stored = [](int64_t i, int64_t j, int64_t k) {
    return static_cast<int>((i * 37 + j * 211 + k * 1009) % 4096) - 2048;  // 12-bit signed range
  };
  rewrite_pixels(
      tmp / "s", v,
      [&](int64_t i, int64_t j, int64_t k) {
        return static_cast<Uint16>((stored(i, j, k) & 0x0FFF) | 0xA000);
      },
      [](DcmDataset& ds) {
        ds.putAndInsertUint16(DCM_PixelRepresentation, 1);
        ds.putAndInsertUint16(DCM_BitsStored, 12);
        ds.putAndInsertUint16(DCM_HighBit, 11);
        ds.putAndInsertString(DCM_RescaleSlope, "2");
        ds.putAndInsertString(DCM_RescaleIntercept, "10");
      });
  const Volume r = read_dicom_series(tmp / "s");
  for (int64_t k = 0; k < v.dims()[2]; ++k)
    for (int64_t j = 0; j < v.dims()[1]; ++j)
      for (int64_t i = 0; i < v.dims()[0]; ++i)
        ASSERT_EQ(r.at(i, j, k), 2 * stored(i, j, k) + 10) << i << "," << j << "," << k;
}

TEST(DicomPixels, EightBitUnsigned) {
  TempDir tmp;
  const Volume v = write_valid(tmp / "s");
  auto value = [](int64_t i, int64_t j, int64_t k) {
    return static_cast<Uint16>((i * 7 + j * 31 + k * 50) % 256);
  };
  rewrite_pixels(
      tmp / "s", v, value,
      [](DcmDataset& ds) {
        ds.putAndInsertUint16(DCM_BitsAllocated, 8);
        ds.putAndInsertUint16(DCM_BitsStored, 8);
        ds.putAndInsertUint16(DCM_HighBit, 7);
      },
      true);
  const Volume r = read_dicom_series(tmp / "s");
  for (int64_t k = 0; k < v.dims()[2]; ++k)
    for (int64_t j = 0; j < v.dims()[1]; ++j)
      for (int64_t i = 0; i < v.dims()[0]; ++i) ASSERT_EQ(r.at(i, j, k), value(i, j, k) - 1024);
}

TEST(DicomPixels, RescaledValuesAreClampedToInt16) {
  TempDir tmp;
  const Volume v = write_valid(tmp / "s", 2);
  rewrite_pixels(
      tmp / "s", v, [](int64_t i, int64_t, int64_t) { return static_cast<Uint16>(i * 10000); },
      [](DcmDataset& ds) { ds.putAndInsertString(DCM_RescaleSlope, "3"); });
  const Volume r = read_dicom_series(tmp / "s");
  EXPECT_EQ(r.at(0, 0, 0), -1024);
  EXPECT_EQ(r.at(6, 0, 0), 32767);  // 3 * 60000 - 1024
}

// ---------------------------------------------------------------- writer

TEST(DicomWrite, WritesCompleteCtImages) {
  TempDir tmp;
  write_dicom_series(make_test_volume(), tmp / "s");
  std::set<std::string> sop_uids;
  for (const fs::path& f : files_by_name(tmp / "s")) {
    sop_uids.insert(read_string(f, DCM_SOPInstanceUID));
    EXPECT_EQ(read_string(f, DCM_SOPClassUID), UID_CTImageStorage);
    EXPECT_EQ(read_string(f, DCM_TransferSyntaxUID), UID_LittleEndianExplicitTransferSyntax);
    EXPECT_EQ(read_string(f, DCM_ImageType), "ORIGINAL\\PRIMARY\\AXIAL");
    EXPECT_EQ(read_string(f, DCM_PhotometricInterpretation), "MONOCHROME2");
    EXPECT_EQ(read_string(f, DCM_RescaleType), "HU");
    EXPECT_EQ(read_string(f, DCM_Modality), "CT");
    DcmFileFormat ff;
    ASSERT_TRUE(ff.loadFile(f.c_str()).good());
    for (const DcmTagKey& key :
         {DCM_PatientName, DCM_PatientBirthDate, DCM_PatientSex, DCM_StudyDate, DCM_StudyTime,
          DCM_ReferringPhysicianName, DCM_StudyID, DCM_AccessionNumber, DCM_SeriesNumber, DCM_KVP,
          DCM_WindowCenter, DCM_WindowWidth, DCM_SliceThickness})
      EXPECT_TRUE(ff.getDataset()->tagExists(key)) << DcmTag(key).getTagName();
  }
  EXPECT_EQ(sop_uids.size(), 4u);
}

TEST(DicomWrite, UnsignedFormRejectsValuesBelowTheIntercept) {
  TempDir tmp;
  Volume v = make_test_volume();
  v.at(2, 3, 1) = -2000;
  EXPECT_THROW(write_dicom_series(v, tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { write_dicom_series(v, tmp / "s"); });
  EXPECT_TRUE(contains(msg, "(2, 3, 1)") && contains(msg, "-2000")) << msg;
  EXPECT_FALSE(fs::exists(tmp / "s"));
  EXPECT_TRUE(fs::is_empty(tmp.path()));  // no temporary directory left behind
}

TEST(DicomWrite, ReplacesAnEarlierSeriesButNoOtherFolder) {
  TempDir tmp;
  write_dicom_series(make_test_volume(7, 5, 6), tmp / "s");
  write_dicom_series(make_test_volume(7, 5, 3), tmp / "s");
  EXPECT_EQ(files_by_name(tmp / "s").size(), 3u);
  fs::create_directories(tmp / "other");
  std::ofstream(tmp / "other" / "notes.txt") << "keep me";
  EXPECT_THROW(write_dicom_series(make_test_volume(), tmp / "other"), InvalidInputError);
  EXPECT_TRUE(fs::exists(tmp / "other" / "notes.txt"));
}

TEST(DicomWrite, RejectsInvalidUid) {
  TempDir tmp;
  Volume v = make_test_volume();
  v.metadata().series_instance_uid = "not-a-uid";
  EXPECT_THROW(write_dicom_series(v, tmp / "s"), InvalidInputError);
  EXPECT_TRUE(
      contains(error_message([&] { write_dicom_series(v, tmp / "s"); }), "series_instance_uid"));
}

// ---------------------------------------------------------------- bad input

TEST(DicomBadInput, EmptyDirectory) {
  TempDir tmp;
  EXPECT_THROW(read_dicom_series(tmp.path()), InvalidInputError);
  EXPECT_TRUE(contains(error_message([&] { read_dicom_series(tmp.path()); }), "no DICOM files"));
}

TEST(DicomBadInput, MissingDirectoryIsAnIoError) {
  TempDir tmp;
  EXPECT_THROW(read_dicom_series(tmp / "absent"), IoError);
}

TEST(DicomBadInput, NonDicomFilesOnly) {
  TempDir tmp;
  std::ofstream(tmp / "readme.txt") << "this is not DICOM\n";
  std::ofstream noise(tmp / "noise.bin", std::ios::binary);
  std::mt19937 rng(7);
  for (int n = 0; n < 100000; ++n) noise.put(static_cast<char>(rng()));
  noise.close();
  std::ofstream(tmp / "empty.dcm");
  EXPECT_THROW(read_dicom_series(tmp.path()), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp.path()); });
  EXPECT_TRUE(contains(msg, "no DICOM files")) << msg;
}

TEST(DicomBadInput, NonDicomFilesBesideASeriesAreSkipped) {
  TempDir tmp;
  const Volume v = write_valid(tmp / "s");
  std::ofstream(tmp / "s" / "readme.txt") << "exported by PACS\n";
  expect_same_volume(v, read_dicom_series(tmp / "s"));
}

TEST(DicomBadInput, DicomDirBesideASeriesIsSkipped) {
  TempDir tmp;
  const Volume v = write_valid(tmp / "s");
  {
    DcmDicomDir dicomdir((tmp / "s" / "DICOMDIR").c_str(), "COLONFLAT");
    ASSERT_TRUE(dicomdir.write().good());
  }
  ASSERT_EQ(read_string(tmp / "s" / "DICOMDIR", DCM_MediaStorageSOPClassUID),
            UID_MediaStorageDirectoryStorage);
  expect_same_volume(v, read_dicom_series(tmp / "s"));
}

TEST(DicomBadInput, NonCtModality) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_all(tmp / "s", [](DcmDataset& ds, int64_t) { ds.putAndInsertString(DCM_Modality, "MR"); });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "modality MR") && contains(msg, "only CT")) << msg;
}

TEST(DicomBadInput, MissingSlice) {
  TempDir tmp;
  write_valid(tmp / "s");
  fs::remove(slice_file(tmp / "s", 2));
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "missing slice") && contains(msg, "1 slice(s) missing")) << msg;
}

TEST(DicomBadInput, DuplicatedSlice) {
  TempDir tmp;
  write_valid(tmp / "s");
  fs::copy_file(slice_file(tmp / "s", 3), tmp / "s" / "copy.dcm");
  edit_file(tmp / "s" / "copy.dcm", [](DcmDataset& ds) {
    char uid[100];
    ds.putAndInsertString(DCM_SOPInstanceUID, dcmGenerateUniqueIdentifier(uid));
  });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "duplicated slice position") && contains(msg, "copy.dcm")) << msg;
}

TEST(DicomBadInput, NonUniformSpacing) {
  TempDir tmp;
  const Volume v = write_valid(tmp / "s");
  const Eigen::Vector3d n = v.geometry().direction.col(2);
  edit_file(slice_file(tmp / "s", 5), [&](DcmDataset& ds) { put_ipp(ds, read_ipp(ds) + 0.4 * n); });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "non-uniform slice spacing") && contains(msg, "IM00006.dcm")) << msg;
}

TEST(DicomBadInput, GantryTiltFromPositions) {
  TempDir tmp;
  const Volume v = write_valid(tmp / "s");
  const Eigen::Vector3d row = v.geometry().direction.col(0);
  edit_all(tmp / "s",
           [&](DcmDataset& ds, int64_t k) { put_ipp(ds, read_ipp(ds) + 0.3 * k * row); });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "gantry-tilted series (13.5 degrees) is not supported")) << msg;
}

TEST(DicomBadInput, GantryTiltFromTag) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_all(tmp / "s",
           [](DcmDataset& ds, int64_t) { ds.putAndInsertString(DCM_GantryDetectorTilt, "15"); });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "gantry-tilted series (15 degrees")) << msg;
}

TEST(DicomBadInput, InconsistentRowsColumns) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_file(slice_file(tmp / "s", 0), [](DcmDataset& ds) { ds.putAndInsertUint16(DCM_Rows, 4); });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "IM00001.dcm: Rows x Columns 4x7 differs")) << msg;
}

TEST(DicomBadInput, InconsistentOrientation) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_file(slice_file(tmp / "s", 4), [](DcmDataset& ds) {
    ds.putAndInsertString(DCM_ImageOrientationPatient, "1\\0\\0\\0\\1\\0");
  });
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "IM00005.dcm: ImageOrientationPatient")) << msg;
}

TEST(DicomBadInput, NonOrthogonalOrientation) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_all(tmp / "s", [](DcmDataset& ds, int64_t) {
    ds.putAndInsertString(DCM_ImageOrientationPatient, "1\\0\\0\\0.5\\0.866\\0");
  });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "orthogonal unit vectors")) << msg;
}

TEST(DicomBadInput, MissingImagePositionPatient) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_file(slice_file(tmp / "s", 3),
            [](DcmDataset& ds) { delete ds.remove(DCM_ImagePositionPatient); });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "IM00004.dcm: ImagePositionPatient (0020,0032) is missing")) << msg;
}

TEST(DicomBadInput, RgbImage) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_all(tmp / "s",
           [](DcmDataset& ds, int64_t) { ds.putAndInsertUint16(DCM_SamplesPerPixel, 3); });
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "SamplesPerPixel")) << msg;
}

TEST(DicomBadInput, UnsupportedBitsAllocated) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_all(tmp / "s",
           [](DcmDataset& ds, int64_t) { ds.putAndInsertUint16(DCM_BitsAllocated, 32); });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "BitsAllocated (0028,0100) is 32")) << msg;
}

TEST(DicomBadInput, TruncatedFile) {
  TempDir tmp;
  write_valid(tmp / "s");
  const fs::path victim = slice_file(tmp / "s", 2);
  fs::resize_file(victim, fs::file_size(victim) / 2);
  EXPECT_THROW(read_dicom_series(tmp / "s"), Error);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "IM00003.dcm") || contains(msg, "missing slice")) << msg;
}

TEST(DicomBadInput, TruncatedLastFileIsNotDroppedSilently) {
  TempDir tmp;
  write_valid(tmp / "s");
  const fs::path victim = slice_file(tmp / "s", 5);
  for (uintmax_t size : {fs::file_size(victim) - 2, uintmax_t{600}, uintmax_t{140}}) {
    fs::resize_file(victim, size);
    const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
    EXPECT_TRUE(contains(msg, "IM00006.dcm")) << size << ": " << msg;
  }
}

TEST(DicomBadInput, PixelDataTooShort) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_file(slice_file(tmp / "s", 1), [](DcmDataset& ds) {
    const std::vector<Uint16> half(17, 0);
    ds.putAndInsertUint16Array(DCM_PixelData, half.data(), half.size());
  });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "IM00002.dcm: PixelData (7FE0,0010) has 34 bytes")) << msg;
}

TEST(DicomBadInput, AbsurdRowsColumnsFailBeforeAllocating) {
  TempDir tmp;
  write_valid(tmp / "s");
  edit_all(tmp / "s", [](DcmDataset& ds, int64_t) {
    ds.putAndInsertUint16(DCM_Rows, 65535);
    ds.putAndInsertUint16(DCM_Columns, 65535);
  });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  const std::string msg = error_message([&] { read_dicom_series(tmp / "s"); });
  EXPECT_TRUE(contains(msg, "65535, above the limit")) << msg;
}

TEST(DicomBadInput, VoxelLimitApplies) {
  TempDir tmp;
  write_valid(tmp / "s");
  VolumeLimits limits;
  limits.max_voxels = 100;
  EXPECT_THROW(read_dicom_series(tmp / "s", limits), InvalidInputError);
  EXPECT_TRUE(
      contains(error_message([&] { read_dicom_series(tmp / "s", limits); }), "exceed the limit"));
}

TEST(DicomBadInput, TwoSeriesChooseTheLargerCtOne) {
  TempDir tmp;
  const Volume big = write_valid(tmp / "dir" / "a", 6);
  Volume small = make_test_volume(7, 5, 2);
  small.metadata().series_instance_uid = "1.2.826.0.1.3680043.10.1000.9";
  write_dicom_series(small, tmp / "dir" / "b");
  const Volume r = read_dicom_series(tmp / "dir");
  expect_same_volume(big, r);
  ASSERT_EQ(r.warnings.size(), 1u);
  const std::string& w = r.warnings[0];
  EXPECT_TRUE(contains(w, "2 series found") &&
              contains(w, big.metadata().series_instance_uid + " (6 slices)"))
      << w;
  EXPECT_FALSE(contains(w, big.metadata().patient_id)) << w;
}

TEST(DicomBadInput, SingleSliceNeedsSliceThickness) {
  TempDir tmp;
  const Volume v = write_valid(tmp / "s", 1);
  const Volume r = read_dicom_series(tmp / "s");
  EXPECT_NEAR(r.geometry().spacing[2], v.geometry().spacing[2], 1e-9);
  EXPECT_TRUE(v.geometry().approx_equal(r.geometry()));
  edit_file(slice_file(tmp / "s", 0), [](DcmDataset& ds) { delete ds.remove(DCM_SliceThickness); });
  EXPECT_THROW(read_dicom_series(tmp / "s"), InvalidInputError);
  EXPECT_TRUE(contains(error_message([&] { read_dicom_series(tmp / "s"); }), "SliceThickness"));
}

/// Corrupting random header bytes must never crash: either a volume or a colonflat::Error.
TEST(DicomBadInput, RandomCorruptionNeverCrashes) {
  TempDir tmp;
  write_valid(tmp / "good", 3);
  std::ifstream in(slice_file(tmp / "good", 1), std::ios::binary);
  const std::string original((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  std::mt19937 rng(42);
  for (int trial = 0; trial < 150; ++trial) {
    fs::remove_all(tmp / "bad");
    fs::copy(tmp / "good", tmp / "bad");
    std::string bytes = original;
    const size_t header = std::min<size_t>(bytes.size(), 1200);
    for (int n = 0; n < 1 + trial % 8; ++n) bytes[rng() % header] = static_cast<char>(rng());
    if (trial % 5 == 0) bytes.resize(rng() % bytes.size());
    std::ofstream(slice_file(tmp / "bad", 1), std::ios::binary | std::ios::trunc) << bytes;
    try {
      (void)read_dicom_series(tmp / "bad");
    } catch (const Error&) {
    }
  }
}

}  // namespace
}  // namespace colonflat
