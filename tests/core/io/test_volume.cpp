#include "core/io/volume.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/common/errors.hpp"
#include "core/io/volume_io.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/volumes.hpp"

namespace colonflat {
namespace {

TEST(VolumeGeometry, IndexAndLpsAreInverse) {
  const Volume v = testing::make_test_volume();
  const Eigen::Vector3d ijk(2.25, 3.5, 1.75);
  const Eigen::Vector3d lps = v.geometry().index_to_lps(ijk);
  EXPECT_LT((v.geometry().lps_to_index(lps) - ijk).norm(), 1e-9);
  const Eigen::Vector4d h =
      v.geometry().index_to_lps_matrix() * Eigen::Vector4d(ijk.x(), ijk.y(), ijk.z(), 1);
  EXPECT_LT((h.head<3>() - lps).norm(), 1e-9);
}

TEST(Volume, TrilinearSamplingIsExactOnALinearField) {
  const Volume v = testing::make_test_volume();  // values are linear in i, j, k
  EXPECT_NEAR(v.sample_index({1.5, 2.25, 0.5}), -1000 + 37 * 1.5 + 211 * 2.25 + 1009 * 0.5, 1e-9);
  EXPECT_EQ(v.sample_index({-0.1, 0, 0}, 77.0), 77.0);
  const Eigen::Vector3d p = v.geometry().index_to_lps({3, 1, 2});
  EXPECT_NEAR(v.sample_lps(p), v.at(3, 1, 2), 1e-9);
}

TEST(Volume, ValidateGeometryNamesTheProblem) {
  VolumeGeometry g;
  g.dims = {10, 0, 10};
  EXPECT_THROW(validate_geometry(g, "x"), InvalidInputError);
  g.dims = {10, 10, 10};
  g.spacing = {1, -1, 1};
  EXPECT_THROW(validate_geometry(g, "x"), InvalidInputError);
  g.spacing = {1, 1, 1};
  g.direction(0, 1) = 0.5;
  EXPECT_THROW(validate_geometry(g, "x"), InvalidInputError);
  g.direction = Eigen::Matrix3d::Identity();
  g.dims = {4000, 4000, 4000};
  try {
    validate_geometry(g, "scan.nii");
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("scan.nii"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("limit"), std::string::npos);
  }
}

TEST(Volume, VoxelCountMustMatch) {
  VolumeGeometry g;
  g.dims = {2, 2, 2};
  EXPECT_THROW(Volume(g, std::vector<int16_t>(7)), InvalidInputError);
}

TEST(Volume, ClampToInt16RoundsAndSaturates) {
  EXPECT_EQ(clamp_to_int16(1.5), 2);
  EXPECT_EQ(clamp_to_int16(-1.5), -2);
  EXPECT_EQ(clamp_to_int16(1e9), 32767);
  EXPECT_EQ(clamp_to_int16(-1e9), -32768);
  EXPECT_EQ(clamp_to_int16(std::nan("")), 0);
}

TEST(VolumeIo, DetectsFormatsAndRejectsUnknown) {
  testing::TempDir dir;
  for (const char* name : {"a.nii", "a.NII.GZ", "a.mhd", "a.mha", "a.txt"})
    std::ofstream(dir / name) << "x";
  EXPECT_EQ(detect_volume_format(dir / "a.nii"), VolumeFormat::kNifti);
  EXPECT_EQ(detect_volume_format(dir / "a.NII.GZ"), VolumeFormat::kNifti);
  EXPECT_EQ(detect_volume_format(dir / "a.mhd"), VolumeFormat::kMetaImage);
  EXPECT_EQ(detect_volume_format(dir / "a.mha"), VolumeFormat::kMetaImage);
  EXPECT_EQ(detect_volume_format(dir.path()), VolumeFormat::kDicomSeries);
  EXPECT_THROW(detect_volume_format(dir / "a.txt"), InvalidInputError);
  EXPECT_THROW(detect_volume_format(dir / "missing.nii"), InvalidInputError);
}

}  // namespace
}  // namespace colonflat
