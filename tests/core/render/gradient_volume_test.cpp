// The precomputed smooth gradient against fields whose gradient is known: a linear ramp (exact
// for the B-spline and the central difference), a Gaussian-blurred plane wall (its normal), the
// border, and the encoding.
#include "core/render/gradient_volume.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/common/errors.hpp"

namespace colonflat::render {
namespace {

Eigen::Vector3f texel(const GradientVolume& g, int i, int j, int k) {
  const int8_t* t = g.texels.data() + ((size_t(k) * g.dims.y() + j) * g.dims.x() + i) * 4;
  return Eigen::Vector3f(t[0], t[1], t[2]) / 127.0f;
}

TEST(GradientVolume, AWeakRampKeepsItsDirectionAndScaledMagnitude) {
  // HU = 2 x + 3 y − z (HU/mm) on a rotated, anisotropic grid: |g| = 3.74 < the reference, so
  // the texel is g / 50 in LPS.
  VolumeGeometry geom;
  geom.dims = {12, 10, 9};
  geom.spacing = {0.8, 1.1, 2.0};
  geom.direction = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  geom.origin = {-5, 3, 10};
  Volume ct(geom, int16_t(0));
  const Eigen::Vector3d grad(2, 3, -1);
  for (int k = 0; k < 9; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 12; ++i)
        ct.at(i, j, k) = int16_t(
            std::lround(grad.dot(geom.index_to_lps(Eigen::Vector3d(i, j, k)) - geom.origin) * 10) /
            10);
  const GradientVolume g = make_gradient_volume(ct);
  ASSERT_EQ(g.texels.size(), size_t(12 * 10 * 9 * 4));
  const Eigen::Vector3f expected = (grad / kGradientReferenceHuPerMm).cast<float>();
  // Inside (two voxels from every face: the border does not reach), the ramp's gradient.
  for (int k = 2; k < 7; ++k)
    for (int j = 2; j < 8; ++j)
      for (int i = 2; i < 10; ++i)
        EXPECT_LT((texel(g, i, j, k) - expected).norm(), 0.03f) << i << " " << j << " " << k;
}

TEST(GradientVolume, AWallGetsItsUnitNormalAndTheBorderIsAir) {
  // A blurred wall x > 10 mm (tissue 40 HU, air −1000), isotropic 1 mm: unit normal +x at the wall.
  VolumeGeometry geom;
  geom.dims = {24, 8, 8};
  geom.spacing = {1, 1, 1};
  Volume ct(geom, int16_t(0));
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 24; ++i)
        ct.at(i, j, k) = int16_t(
            std::lround(-1000 + 1040 * 0.5 * std::erfc(-(i - 10.0) / (0.8 * std::sqrt(2.0)))));
  const GradientVolume g = make_gradient_volume(ct);
  for (int i = 9; i <= 11; ++i)
    EXPECT_LT((texel(g, i, 4, 4) - Eigen::Vector3f(1, 0, 0)).norm(), 0.02f);
  // Tissue at the last column meets the air outside the grid (−1024 HU): the gradient flips.
  EXPECT_LT(texel(g, 23, 4, 4).x(), -0.9f);
  // Deep in the air, nothing.
  EXPECT_LT(texel(g, 2, 4, 4).norm(), 0.02f);
}

TEST(GradientVolume, RejectsAnEmptyCt) {
  EXPECT_THROW((void)make_gradient_volume(Volume()), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::render
