// The terrace-energy yardstick against images whose answer is known: flat and slowly varying
// images have none, a fine sinusoid has its RMS, and the masks keep edges out.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"
#include "core/render/image_quality.hpp"

namespace colonflat::render {
namespace {

RgbaImage grey(int w, int h, auto&& luma_at) {
  RgbaImage im(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto v = uint8_t(std::lround(luma_at(x, y)));
      uint8_t* p = im.at(x, y);
      p[0] = p[1] = p[2] = v;
      p[3] = 255;
    }
  return im;
}

std::vector<uint8_t> all(int w, int h) { return std::vector<uint8_t>(size_t(w) * h, 1); }

TEST(TerraceEnergy, FlatAndSlowImagesHaveNone) {
  const TerraceEnergy flat =
      terrace_energy(grey(128, 128, [](int, int) { return 150.0; }), all(128, 128));
  EXPECT_NEAR(flat.residual_percent, 0.0, 1e-9);
  EXPECT_NEAR(flat.mean_luma, 150.0, 1e-9);
  // A ramp of 60 levels across the image: a low-pass keeps it; what remains is the 8-bit
  // staircase, 1/√12 of a level: 0.29 / 130 = 0.22 % of the mean.
  const TerraceEnergy ramp = terrace_energy(
      grey(256, 256, [](int x, int) { return 100.0 + 60.0 * x / 255.0; }), all(256, 256));
  EXPECT_LT(ramp.residual_percent, 0.25);
  EXPECT_LT(ramp.p99_percent, 0.5);
}

TEST(TerraceEnergy, FineRingsAreMeasuredAtTheirAmplitude) {
  // Rings of period 8 px and amplitude 4 on 160: RMS 4/√2 = 1.77 % of the mean; p99 ≈ 2.5 %.
  const TerraceEnergy e = terrace_energy(
      grey(256, 256,
           [](int x, int y) {
             return 160.0 + 4.0 * std::sin(2 * std::numbers::pi * std::hypot(x, y) / 8.0);
           }),
      all(256, 256));
  EXPECT_NEAR(e.residual_percent, 100.0 * 4.0 / std::sqrt(2.0) / 160.0, 0.15);
  EXPECT_NEAR(e.p99_percent, 2.5, 0.3);
}

TEST(TerraceEnergy, TheMaskKeepsTheBackgroundOut) {
  // A bright disk on black: measured only inside the disk, away from its rim, it is flat.
  const int n = 256;
  auto disk = [&](int x, int y) { return std::hypot(x - 128.0, y - 128.0) < 100 ? 1 : 0; };
  std::vector<uint8_t> mask(size_t(n) * n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) mask[size_t(y) * n + x] = uint8_t(disk(x, y));
  const TerraceEnergy e =
      terrace_energy(grey(n, n, [&](int x, int y) { return 180.0 * disk(x, y); }), mask);
  EXPECT_NEAR(e.residual_percent, 0.0, 1e-9);
  EXPECT_GT(e.pixels, 1000);
  EXPECT_LT(e.pixels, int64_t(3.15 * 100 * 100));
}

TEST(TerraceEnergy, RejectsBadArguments) {
  const RgbaImage im = grey(16, 16, [](int, int) { return 1.0; });
  EXPECT_THROW((void)terrace_energy(im, all(16, 15)), InvalidInputError);
  EXPECT_THROW((void)terrace_energy(im, all(16, 16), 0), InvalidInputError);
  // Too small for a 12-pixel Gaussian to find a pixel with its whole kernel inside.
  EXPECT_THROW((void)terrace_energy(im, all(16, 16), 12), InvalidInputError);
}

TEST(SmoothDepthMask, DropsDepthJumpsAndMisses) {
  const int w = 64, h = 32;
  std::vector<float> depth(size_t(w) * h, 20.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 40; x < w; ++x) depth[size_t(y) * w + x] = 60.0f;  // an occluding edge at x = 40
  depth[size_t(5) * w + 10] = INFINITY;                             // a miss
  const std::vector<uint8_t> m = smooth_depth_mask(depth, w, h, 0.05, 2);
  EXPECT_EQ(m[size_t(16) * w + 20], 1);
  EXPECT_EQ(m[size_t(16) * w + 39], 0);
  EXPECT_EQ(m[size_t(16) * w + 42], 0);
  EXPECT_EQ(m[size_t(16) * w + 50], 1);
  EXPECT_EQ(m[size_t(5) * w + 10], 0);
  EXPECT_EQ(m[size_t(6) * w + 11], 0);
  EXPECT_THROW((void)smooth_depth_mask(depth, w, h + 1), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::render
