// The overlap band across the cut (core/render/flat_band.hpp): its size rule, the wrap of u into
// the rectangle, the periodic pieces the ray casters draw, and on the analytic cylinder, the
// band rendered and located as the periodic repeat of the wall it is.
#include "core/render/flat_band.hpp"

#include <gtest/gtest.h>

#include "core/common/errors.hpp"
#include "core/render/wall_locator.hpp"
#include "tests/core/render/render_test_support.hpp"

namespace colonflat::testing {
namespace {

using render::Backend;
using render::flat_band_mm;
using render::flat_periodic_pieces;
using render::flat_twin_u;
using render::flat_wrap_u;
using render::FlatRequest;

const CylinderSpec kSpec;
const double kW = 2 * kPi * kSpec.radius_mm;  // 94.2 mm: the band is the 15 mm minimum
const double kH = kSpec.length_mm;

TEST(FlatBand, IsFifteenMillimetresOrATenthOfTheCircumference) {
  EXPECT_DOUBLE_EQ(flat_band_mm(94), 15);
  EXPECT_DOUBLE_EQ(flat_band_mm(150), 15);
  EXPECT_DOUBLE_EQ(flat_band_mm(200), 20);
  EXPECT_DOUBLE_EQ(flat_band_mm(1e-3), 15);
  EXPECT_THROW((void)flat_band_mm(0), InvalidInputError);
  EXPECT_THROW((void)flat_band_mm(-3), InvalidInputError);
  EXPECT_THROW((void)flat_band_mm(std::nan("")), InvalidInputError);
  EXPECT_THROW((void)flat_band_mm(INFINITY), InvalidInputError);
}

TEST(FlatBand, WrapLeavesTheRectangleAloneAndFoldsTheBandOntoIt) {
  EXPECT_EQ(flat_wrap_u(0, 100), 0);
  EXPECT_EQ(flat_wrap_u(100, 100), 100);  // the cut's far side stays where it is
  EXPECT_EQ(flat_wrap_u(37.5, 100), 37.5);
  EXPECT_DOUBLE_EQ(flat_wrap_u(-15, 100), 85);
  EXPECT_DOUBLE_EQ(flat_wrap_u(112, 100), 12);
  EXPECT_DOUBLE_EQ(flat_wrap_u(-100, 100), 0);
  EXPECT_DOUBLE_EQ(flat_wrap_u(250, 100), 50);
  EXPECT_THROW((void)flat_wrap_u(NAN, 100), InvalidInputError);
  EXPECT_THROW((void)flat_wrap_u(1, 0), InvalidInputError);
}

TEST(FlatBand, TwinIsTheOtherPlaceOfAPointNearTheCut) {
  EXPECT_DOUBLE_EQ(*flat_twin_u(3, 100), 103);
  EXPECT_DOUBLE_EQ(*flat_twin_u(15, 100), 115);
  EXPECT_DOUBLE_EQ(*flat_twin_u(90, 100), -10);
  EXPECT_FALSE(flat_twin_u(50, 100));
  EXPECT_THROW((void)flat_twin_u(-1, 100), InvalidInputError);
  EXPECT_THROW((void)flat_twin_u(101, 100), InvalidInputError);
}

TEST(FlatBand, PiecesCutARangeAtEveryPeriod) {
  using Pieces = std::vector<render::FlatPeriodicPiece>;
  const auto same = [](const Pieces& a, const Pieces& b) {
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_DOUBLE_EQ(a[i].u0, b[i].u0) << i;
      EXPECT_DOUBLE_EQ(a[i].u1, b[i].u1) << i;
      EXPECT_EQ(a[i].period, b[i].period) << i;
    }
  };
  same(flat_periodic_pieces(0, 100, 100), {{0, 100, 0}});
  same(flat_periodic_pieces(-15, 0, 100), {{85, 100, -1}});  // nothing of zero length at 0
  same(flat_periodic_pieces(-15, 115, 100), {{85, 100, -1}, {0, 100, 0}, {0, 15, 1}});
  same(flat_periodic_pieces(90, 110, 100), {{90, 100, 0}, {0, 10, 1}});
  same(flat_periodic_pieces(-100, 200, 100), {{0, 100, -1}, {0, 100, 0}, {0, 100, 1}});
  EXPECT_THROW((void)flat_periodic_pieces(5, 5, 100), InvalidInputError);
  EXPECT_THROW((void)flat_periodic_pieces(-200, 200, 100), InvalidInputError);
  EXPECT_THROW((void)flat_periodic_pieces(0, NAN, 100), InvalidInputError);
}

// The strip [u0, u1] × [20, 100] mm at 60 × 320 pixels (4 px/mm for a 15 mm band).
FlatRequest strip(double u0, double u1) {
  FlatRequest r;
  r.u0 = u0, r.u1 = u1, r.v0 = 20, r.v1 = 100;
  r.width = 60, r.height = 320;
  return r;
}

int differing_pixels(const render::RgbaImage& a, const render::RgbaImage& b) {
  int n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) n += !std::equal(a.at(x, y), a.at(x, y) + 4, b.at(x, y));
  return n;
}

class FlatBandBothBackends : public ::testing::TestWithParam<Backend> {};

// The band is the wall across the cut, not a copy of pixels: rendered for itself, it equals the
// render of its twin inside the rectangle pixel for pixel, on both sides.
TEST_P(FlatBandBothBackends, BandRendersEqualTheirTwinsPixelForPixel) {
  render::Renderer& r = cylinder_renderer(GetParam());
  if (GetParam() == Backend::kAuto) COLONFLAT_REQUIRE_GPU(r);
  const double b = flat_band_mm(kW);
  const render::RgbaImage below = r.render_flat(strip(-b, 0)),
                          twin = r.render_flat(strip(kW - b, kW));
  EXPECT_EQ(differing_pixels(below, twin), 0);
  const render::RgbaImage above = r.render_flat(strip(kW, kW + b)),
                          start = r.render_flat(strip(0, b));
  EXPECT_EQ(differing_pixels(above, start), 0);
  int dark = 0;
  for (int y = 0; y < below.height; ++y)
    for (int x = 0; x < below.width; ++x) dark += luma(below, x, y) < 20;
  EXPECT_EQ(dark, 0) << "the band shows wall everywhere";
}

INSTANTIATE_TEST_SUITE_P(Backends, FlatBandBothBackends, kBothBackends, backend_name);

// The whole image, band included, still agrees between the GPU and the CPU reference.
TEST(FlatBand, GpuMatchesCpuAcrossTheCut) {
  render::Renderer& gpu = cylinder_renderer(Backend::kAuto);
  COLONFLAT_REQUIRE_GPU(gpu);
  const double b = flat_band_mm(kW);
  FlatRequest req;
  req.u0 = -b, req.u1 = kW + b, req.v0 = 0, req.v1 = kH;
  req.width = 248, req.height = 240;
  const render::RgbaImage g = gpu.render_flat(req);
  dump_image("flat_band_gpu", g);
  const double db = psnr(g, cylinder_renderer(Backend::kCpu).render_flat(req));
  std::printf("flat with band GPU vs CPU PSNR %.1f dB\n", db);
  EXPECT_GE(db, 35.0);
}

// Chunks that straddle the cut are drawn in pieces; the seams between chunks and pieces vanish.
TEST(FlatBand, ChunkedDrawsAcrossTheCutAreSeamless) {
  render::Renderer& whole = cylinder_renderer(Backend::kAuto);
  COLONFLAT_REQUIRE_GPU(whole);
  const auto chunked = chunked_cylinder_renderer(64);
  const double b = flat_band_mm(kW);
  FlatRequest req;
  req.u0 = -b, req.u1 = kW + b, req.v0 = 0, req.v1 = kH;
  req.width = 150, req.height = 190;  // 3 × 3 chunks, the first and last across the cut
  EXPECT_GE(psnr(whole.render_flat(req), chunked->render_flat(req)), 50.0);
}

TEST(FlatBand, RegionsBeyondAPeriodAreRefused) {
  render::Renderer& r = cylinder_renderer(Backend::kCpu);
  EXPECT_THROW((void)r.render_flat(strip(-kW - 1, 0)), InvalidInputError);
  EXPECT_THROW((void)r.render_flat(strip(kW, 2 * kW + 1)), InvalidInputError);
  EXPECT_NO_THROW((void)r.render_flat(strip(-kW, -kW + 5)));
}

// map(u) = map(u ± W) to float precision over the whole band, on the exact cylinder.
TEST(FlatBand, LocatorMapsTheBandToItsTwinsWallPoint) {
  const render::WallLocator locator(default_cylinder_scene());
  const double b = flat_band_mm(kW);
  int checked = 0;
  for (double v = 0.5; v < kH; v += 7.3)
    for (double u = 0; u <= kW; u += 0.37) {
      const auto twin = flat_twin_u(u, kW);
      if (!twin) continue;
      const auto a = locator.at_uv(u, v), c = locator.at_uv(*twin, v);
      ASSERT_TRUE(a && c) << u << " " << v;
      EXPECT_LT((a->position_lps - c->position_lps).norm(), 2e-5) << u << " " << *twin;
      // Both canonical: equal, but on the cut itself, which is u = 0 and u = W at once.
      const double du = a->uv.x() - c->uv.x();
      EXPECT_LT(std::abs(du - kW * std::round(du / kW)), 2e-5) << u << " " << *twin;
      EXPECT_NEAR(a->uv.y(), c->uv.y(), 2e-5);
      EXPECT_NEAR(a->camera_s_mm, c->camera_s_mm, 2e-5);
      // And it is the cylinder's own point at that angle (the mesh is a 96-gon: 8 µm off).
      const double angle = u / kSpec.radius_mm * 180 / kPi;
      EXPECT_LT((c->position_lps - cylinder_point(kSpec.radius_mm, angle, v)).norm(), 0.02);
      ++checked;
    }
  EXPECT_GT(checked, 1000);
  EXPECT_THROW((void)locator.at_uv(-b - 0.1, 10), InvalidInputError);
  EXPECT_THROW((void)locator.at_uv(kW + b + 0.1, 10), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::testing
