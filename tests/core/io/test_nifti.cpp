#include "core/io/nifti.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <fstream>

#include "core/common/errors.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/volumes.hpp"

namespace colonflat {
namespace {
using testing::make_test_volume;
using testing::TempDir;
namespace fs = std::filesystem;

// Byte offsets of NIfTI-1 header fields (from nifti1.h), for hand-made and corrupted files.
constexpr size_t kDim = 40, kDatatype = 70, kBitpix = 72, kPixdim = 76, kVoxOffset = 108,
                 kSclSlope = 112, kSclInter = 116, kQformCode = 252, kSformCode = 254,
                 kQuatern = 256, kSrow = 280, kMagic = 344;

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}
template <typename T>
void poke(std::string& bytes, size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof(T));
}

void expect_same_volume(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.dims(), b.dims());
  EXPECT_TRUE(a.geometry().approx_equal(b.geometry(), 1e-3));
  EXPECT_TRUE(std::equal(a.voxels().begin(), a.voxels().end(), b.voxels().begin()));
}

template <typename F>
void expect_invalid(const fs::path& path, F&& mutate, const std::string& needle) {
  std::string bytes = read_bytes(path);
  mutate(bytes);
  const fs::path bad = path.parent_path() / ("bad-" + path.filename().string());
  write_bytes(bad, bytes);
  try {
    (void)read_nifti(bad);
    ADD_FAILURE() << "expected InvalidInputError mentioning '" << needle << "'";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos)
        << "message names the file: " << e.what();
  }
}

TEST(Nifti, RoundTripUncompressedAndGzip) {
  TempDir dir;
  const Volume v = make_test_volume();
  for (const char* name : {"v.nii", "v.nii.gz"}) {
    write_nifti(v, dir / name);
    expect_same_volume(v, read_nifti(dir / name));
  }
  EXPECT_LT(fs::file_size(dir / "v.nii.gz"), fs::file_size(dir / "v.nii"));
}

TEST(Nifti, RoundTripImproperFrameUsesQfac) {
  TempDir dir;
  Volume v = make_test_volume();
  VolumeGeometry g = v.geometry();
  g.direction.col(2) *= -1.0;  // left-handed grid, as some scanners write
  Volume flipped(g, std::vector<int16_t>(v.voxels().begin(), v.voxels().end()));
  write_nifti(flipped, dir / "f.nii");
  expect_same_volume(flipped, read_nifti(dir / "f.nii"));
  // The qform alone must describe the same grid.
  std::string bytes = read_bytes(dir / "f.nii");
  poke<int16_t>(bytes, kSformCode, 0);
  write_bytes(dir / "q.nii", bytes);
  expect_same_volume(flipped, read_nifti(dir / "q.nii"));
}

TEST(Nifti, QformOnlyFloatDataWithScalingConvertsRasToLps) {
  // A hand-made header: 3x2x2 float32, a 90° rotation about z in the qform, slope 2, inter -1024.
  TempDir dir;
  std::string bytes(352, '\0');
  poke<int32_t>(bytes, 0, 348);
  const int16_t dim[8] = {3, 3, 2, 2, 1, 1, 1, 1};
  std::memcpy(bytes.data() + kDim, dim, sizeof dim);
  poke<int16_t>(bytes, kDatatype, 16);
  poke<int16_t>(bytes, kBitpix, 32);
  const float pixdim[8] = {1, 0.5f, 0.75f, 2.0f, 0, 0, 0, 0};
  std::memcpy(bytes.data() + kPixdim, pixdim, sizeof pixdim);
  poke<float>(bytes, kVoxOffset, 352);
  poke<float>(bytes, kSclSlope, 2.0f);
  poke<float>(bytes, kSclInter, -1024.0f);
  poke<int16_t>(bytes, kQformCode, 1);
  const float s = std::sqrt(0.5f);  // quaternion (a, b, c, d) = (s, 0, 0, s): +90° about z
  const float quat[6] = {0, 0, s, 10, 20, 30};
  std::memcpy(bytes.data() + kQuatern, quat, sizeof quat);
  std::memcpy(bytes.data() + kMagic, "n+1", 4);
  for (int n = 0; n < 12; ++n) {
    const float value = 100.0f + float(n);
    bytes.append(reinterpret_cast<const char*>(&value), 4);
  }
  write_bytes(dir / "h.nii", bytes);
  const Volume v = read_nifti(dir / "h.nii");
  ASSERT_EQ(v.dims(), (std::array<int64_t, 3>{3, 2, 2}));
  EXPECT_EQ(v.at(1, 1, 1), 2 * (100 + 1 + 3 + 6) - 1024);
  // RAS: i axis -> +y (0.5 mm), j axis -> -x (0.75 mm), k -> +z (2 mm), offset (10, 20, 30).
  // Voxel (1, 2, 1): RAS (10 - 1.5, 20 + 0.5, 32) -> LPS (-8.5, -20.5, 32).
  const Eigen::Vector3d lps = v.geometry().index_to_lps({1, 2, 1});
  EXPECT_NEAR(lps.x(), -8.5, 1e-5);
  EXPECT_NEAR(lps.y(), -20.5, 1e-5);
  EXPECT_NEAR(lps.z(), 32.0, 1e-5);
  EXPECT_NEAR(v.geometry().spacing.y(), 0.75, 1e-6);
}

TEST(Nifti, BigEndianFileReads) {
  TempDir dir;
  const Volume v = make_test_volume(3, 2, 2);
  write_nifti(v, dir / "le.nii");
  std::string bytes = read_bytes(dir / "le.nii");
  // Swap every header field and every voxel: int16 data and the fields we rely on.
  auto swap_at = [&](size_t offset, size_t width) {
    std::reverse(bytes.begin() + offset, bytes.begin() + offset + width);
  };
  swap_at(0, 4);
  for (size_t n = 0; n < 8; ++n) swap_at(kDim + 2 * n, 2);
  swap_at(kDatatype, 2);
  swap_at(kBitpix, 2);
  for (size_t n = 0; n < 8; ++n) swap_at(kPixdim + 4 * n, 4);
  swap_at(kVoxOffset, 4);
  swap_at(kSclSlope, 4);
  swap_at(kSclInter, 4);
  swap_at(kQformCode, 2);
  swap_at(kSformCode, 2);
  for (size_t n = 0; n < 6; ++n) swap_at(kQuatern + 4 * n, 4);
  for (size_t n = 0; n < 12; ++n) swap_at(kSrow + 4 * n, 4);
  for (size_t n = 352; n + 1 < bytes.size(); n += 2) swap_at(n, 2);
  write_bytes(dir / "be.nii", bytes);
  expect_same_volume(v, read_nifti(dir / "be.nii"));
}

class NiftiBadInput : public ::testing::Test {
 protected:
  void SetUp() override { write_nifti(make_test_volume(), good_); }
  TempDir dir_;
  fs::path good_ = dir_ / "good.nii";
};

TEST_F(NiftiBadInput, WrongMagic) {
  expect_invalid(
      good_, [](std::string& b) { std::memcpy(b.data() + kMagic, "abc", 4); }, "magic");
}
TEST_F(NiftiBadInput, NotANiftiHeader) {
  expect_invalid(
      good_, [](std::string& b) { poke<int32_t>(b, 0, 1234); }, "not a NIfTI-1 file");
}
TEST_F(NiftiBadInput, Nifti2IsNamed) {
  expect_invalid(
      good_, [](std::string& b) { poke<int32_t>(b, 0, 540); }, "NIfTI-2");
}
TEST_F(NiftiBadInput, TwoFileFormIsNamed) {
  expect_invalid(
      good_, [](std::string& b) { std::memcpy(b.data() + kMagic, "ni1", 4); }, ".hdr/.img");
}
TEST_F(NiftiBadInput, ZeroDimension) {
  expect_invalid(
      good_, [](std::string& b) { poke<int16_t>(b, kDim + 4, 0); }, "dim[2] is 0");
}
TEST_F(NiftiBadInput, NegativeDimension) {
  expect_invalid(
      good_, [](std::string& b) { poke<int16_t>(b, kDim + 2, -5); }, "dim[1] is -5");
}
TEST_F(NiftiBadInput, BadRank) {
  expect_invalid(
      good_, [](std::string& b) { poke<int16_t>(b, kDim, 9); }, "dim[0] is 9");
}
TEST_F(NiftiBadInput, TimeSeriesRejected) {
  expect_invalid(
      good_,
      [](std::string& b) {
        poke<int16_t>(b, kDim, 4);
        poke<int16_t>(b, kDim + 8, 12);
      },
      "only 3D volumes");
}
TEST_F(NiftiBadInput, AbsurdDimensionsRejectedBeforeAllocating) {
  expect_invalid(
      good_,
      [](std::string& b) {
        for (int a = 1; a <= 3; ++a) poke<int16_t>(b, kDim + 2 * a, 4000);
      },
      "exceed the limit");
}
TEST_F(NiftiBadInput, TruncatedData) {
  expect_invalid(
      good_, [](std::string& b) { b.resize(b.size() - 10); }, "truncated");
}
TEST_F(NiftiBadInput, TruncatedHeader) {
  expect_invalid(
      good_, [](std::string& b) { b.resize(100); }, "truncated");
}
TEST_F(NiftiBadInput, UnsupportedDatatype) {
  expect_invalid(
      good_, [](std::string& b) { poke<int16_t>(b, kDatatype, 128); }, "datatype 128");
}
TEST_F(NiftiBadInput, BitpixMismatch) {
  expect_invalid(
      good_, [](std::string& b) { poke<int16_t>(b, kBitpix, 8); }, "bitpix");
}
TEST_F(NiftiBadInput, VoxOffsetInsideHeader) {
  expect_invalid(
      good_, [](std::string& b) { poke<float>(b, kVoxOffset, 12.0f); }, "vox_offset");
}
TEST_F(NiftiBadInput, NonFiniteTransform) {
  expect_invalid(
      good_, [](std::string& b) { poke<float>(b, kSrow + 4, std::nanf("")); }, "not finite");
}
TEST_F(NiftiBadInput, ShearedTransform) {
  expect_invalid(
      good_,
      [](std::string& b) {
        poke<float>(b, kSrow + 4, 0.9f * *reinterpret_cast<float*>(b.data() + kSrow));
      },
      "shear");
}
TEST_F(NiftiBadInput, ZeroVoxelSize) {
  expect_invalid(
      good_,
      [](std::string& b) {
        poke<int16_t>(b, kSformCode, 0);
        poke<int16_t>(b, kQformCode, 0);
        poke<float>(b, kPixdim + 8, 0.0f);
      },
      "zero");
}

TEST(NiftiGzip, CorruptAndTruncatedStreams) {
  TempDir dir;
  write_nifti(make_test_volume(40, 30, 20), dir / "v.nii.gz");
  std::string bytes = read_bytes(dir / "v.nii.gz");
  write_bytes(dir / "cut.nii.gz", bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW((void)read_nifti(dir / "cut.nii.gz"), InvalidInputError);
  std::string corrupt = bytes;
  for (size_t n = 40; n < corrupt.size(); n += 7) corrupt[n] = static_cast<char>(corrupt[n] ^ 0x5a);
  write_bytes(dir / "corrupt.nii.gz", corrupt);
  EXPECT_THROW((void)read_nifti(dir / "corrupt.nii.gz"), InvalidInputError);
}

TEST(NiftiFiles, MissingFileIsAnIoError) {
  EXPECT_THROW((void)read_nifti("/nonexistent/dir/ct.nii"), IoError);
}

TEST(NiftiFiles, FailedWriteLeavesNothingBehind) {
  TempDir dir;
  EXPECT_THROW(write_nifti(make_test_volume(), dir / "missing-subdir" / "v.nii"), IoError);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

}  // namespace
}  // namespace colonflat
