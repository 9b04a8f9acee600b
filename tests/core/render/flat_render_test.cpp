// The flattened view on the procedural cylinder: coverage, polyps, the fold-hidden bump, real
// zoom, chunking, the overlay modes, and the GPU held to the CPU reference.
#include <gtest/gtest.h>

#include "tests/core/render/render_test_support.hpp"

namespace colonflat::testing {
namespace {

using render::Backend;
using render::FlatRequest;
using render::RenderMode;
using render::RgbaImage;

const CylinderSpec kSpec;
const double kW = 2 * kPi * kSpec.radius_mm;
const double kH = kSpec.length_mm;

// A square region of side `side` mm centred on (u, v) at `px_per_mm`.
FlatRequest region_around(Eigen::Vector2d uv, double side, double px_per_mm,
                          RenderMode mode = RenderMode::kEndoluminal) {
  FlatRequest r;
  r.u0 = std::clamp(uv.x() - side / 2, 0.0, kW - side);
  r.v0 = std::clamp(uv.y() - side / 2, 0.0, kH - side);
  r.u1 = r.u0 + side;
  r.v1 = r.v0 + side;
  r.width = r.height = int(std::round(side * px_per_mm));
  r.mode = mode;
  return r;
}

// Pixel coordinates of (u, v) in a request's image.
Eigen::Vector2d to_pixel(const FlatRequest& r, Eigen::Vector2d uv) {
  return {(uv.x() - r.u0) / (r.u1 - r.u0) * r.width, (uv.y() - r.v0) / (r.v1 - r.v0) * r.height};
}

class FlatRenderBothBackends : public ::testing::TestWithParam<Backend> {
 protected:
  render::Renderer& renderer() {
    render::Renderer& r = cylinder_renderer(GetParam());
    return r;
  }
};

TEST_P(FlatRenderBothBackends, FullImageCoversTheRectangle) {
  render::Renderer& r = renderer();
  if (GetParam() == Backend::kAuto) COLONFLAT_REQUIRE_GPU(r);
  FlatRequest req;
  req.u1 = kW;
  req.v1 = kH;
  req.width = 188;
  req.height = 240;
  const RgbaImage im = r.render_flat(req);
  dump_image(std::string("flat_full_") + (GetParam() == Backend::kCpu ? "cpu" : "gpu"), im);
  ASSERT_EQ(im.width, 188);
  ASSERT_EQ(im.height, 240);
  int dark = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) dark += luma(im, x, y) < 20;  // the background is black
  EXPECT_EQ(dark, 0) << "pixels without wall";
  // Plain wall facing the axis camera: lit head-on, the same colour everywhere.
  const Eigen::Vector2d plain(kW * 0.6, 10.0);
  const Eigen::Vector2d px = to_pixel(req, plain);
  EXPECT_GT(luma(im, int(px.x()), int(px.y())), 150);
}

TEST_P(FlatRenderBothBackends, PolypsStandOutFromTheWall) {
  render::Renderer& r = renderer();
  if (GetParam() == Backend::kAuto) COLONFLAT_REQUIRE_GPU(r);
  for (const Bump& b : kSpec.bumps) {
    if (b.radius_mm < 2) continue;  // the small detail bump has its own test
    SCOPED_TRACE("bump at " + std::to_string(b.angle_deg) + "°, z " + std::to_string(b.z_mm));
    const Eigen::Vector2d uv = bump_uv(kSpec, b);
    const FlatRequest req = region_around(uv, 16, 4);
    const RgbaImage im = r.render_flat(req);
    const Eigen::Vector2d c = to_pixel(req, uv);
    const double px_r = b.radius_mm * 4;
    // The wall beside the bump (at the same height) is the reference.
    const double wall = mean_luma_in(im, c.x() + 1.7 * px_r, c.y(), 0.3 * px_r);
    const double wall_dev =
        mean_abs_luma_deviation(im, c.x() + 1.7 * px_r, c.y(), 0.3 * px_r, wall);
    const double bump_dev = mean_abs_luma_deviation(im, c.x(), c.y(), px_r, wall);
    EXPECT_LT(wall_dev, 3.0);
    EXPECT_GT(bump_dev, 20.0) << "the bump's shading does not differ from the wall's";
  }
}

TEST_P(FlatRenderBothBackends, BumpBehindTheFoldIsVisible) {
  render::Renderer& r = renderer();
  if (GetParam() == Backend::kAuto) COLONFLAT_REQUIRE_GPU(r);
  const Bump& hidden = kSpec.bumps[2];
  ASSERT_GT(hidden.z_mm, kSpec.fold_z_mm);  // behind the fold, seen from the rectum end
  const Eigen::Vector2d uv = bump_uv(kSpec, hidden);
  const FlatRequest req = region_around(uv, 16, 4);
  const RgbaImage im = r.render_flat(req);
  const Eigen::Vector2d c = to_pixel(req, uv);
  const double px_r = hidden.radius_mm * 4;
  const double wall = mean_luma_in(im, c.x() + 1.7 * px_r, c.y(), 0.3 * px_r);
  EXPECT_GT(mean_abs_luma_deviation(im, c.x(), c.y(), px_r, wall), 20.0);
}

TEST_P(FlatRenderBothBackends, ZoomedTileShowsDetailNotMagnifiedPixels) {
  render::Renderer& r = renderer();
  if (GetParam() == Backend::kAuto) COLONFLAT_REQUIRE_GPU(r);
  // Around the small bump (1.2 mm): 1 px/mm sees a smudge of a few pixels, 10 px/mm its shape.
  const Eigen::Vector2d uv = bump_uv(kSpec, kSpec.bumps[3]);
  const FlatRequest coarse = region_around(uv, 24, 1);
  FlatRequest fine = coarse;
  fine.width = fine.height = coarse.width * 10;
  const RgbaImage lo = r.render_flat(coarse), hi = r.render_flat(fine);
  dump_image("zoom_1x", lo);
  dump_image("zoom_10x", hi);
  const RgbaImage up = upscale_bilinear(lo, 10);
  // Detail beyond the coarse tile's resolution: what a 10× box-down / bilinear-up round trip
  // removes. Magnified pixels have (almost) none.
  const double detail_hi = fine_detail_energy(hi, 10), detail_up = fine_detail_energy(up, 10);
  EXPECT_GT(detail_hi, 4.0 * detail_up) << "hi " << detail_hi << ", upscaled " << detail_up;
  EXPECT_GT(detail_hi, 1.0);
}

TEST_P(FlatRenderBothBackends, DistortionOverlayFollowsTheScalar) {
  render::Renderer& r = renderer();
  if (GetParam() == Backend::kAuto) COLONFLAT_REQUIRE_GPU(r);
  // log_area = 0.3 sin θ: red at θ = 90°, blue at 270° (sampled at z = 105, away from bumps).
  FlatRequest req;
  req.u1 = kW;
  req.v0 = 100;
  req.v1 = 110;
  req.width = 94;
  req.height = 10;
  req.mode = RenderMode::kDistortion;
  req.shading.overlay = "log_area";
  const RgbaImage im = r.render_flat(req);
  const uint8_t* warm = im.at(94 / 4, 5);
  const uint8_t* cold = im.at(3 * 94 / 4, 5);
  EXPECT_GT(int(warm[0]), int(warm[2]) + 60);
  EXPECT_GT(int(cold[2]), int(cold[0]) + 60);
}

TEST_P(FlatRenderBothBackends, CurvatureModeMarksPolypsConvex) {
  render::Renderer& r = renderer();
  if (GetParam() == Backend::kAuto) COLONFLAT_REQUIRE_GPU(r);
  const Bump& b = kSpec.bumps[0];
  const FlatRequest req = region_around(bump_uv(kSpec, b), 16, 4, RenderMode::kCurvature);
  const RgbaImage im = r.render_flat(req);
  const Eigen::Vector2d c = to_pixel(req, bump_uv(kSpec, b));
  const uint8_t* apex = im.at(int(c.x()), int(c.y()));
  const uint8_t* wall = im.at(int(c.x() + 1.8 * b.radius_mm * 4), int(c.y()));
  EXPECT_GT(int(apex[0]), int(apex[2]) + 60) << "a polyp is convex: red";
  EXPECT_GT(int(wall[2]), int(wall[0])) << "the inside of a tube is concave: blue-ish";
}

INSTANTIATE_TEST_SUITE_P(Backends, FlatRenderBothBackends, kBothBackends, backend_name);

TEST(FlatRender, GpuMatchesCpuInEveryMode) {
  render::Renderer& gpu = cylinder_renderer(Backend::kAuto);
  COLONFLAT_REQUIRE_GPU(gpu);
  render::Renderer& cpu = cylinder_renderer(Backend::kCpu);
  for (const RenderMode mode : {RenderMode::kEndoluminal, RenderMode::kTranslucent,
                                RenderMode::kCurvature, RenderMode::kDistortion}) {
    SCOPED_TRACE(render::to_string(mode));
    FlatRequest req;
    req.u1 = kW;
    req.v1 = kH;
    req.width = 188;
    req.height = 240;
    req.mode = mode;
    req.shading.overlay = "log_area";
    const RgbaImage g = gpu.render_flat(req);
    dump_image("flat_" + render::to_string(mode), g);
    const double db = psnr(g, cpu.render_flat(req));
    EXPECT_GE(db, 35.0);
    std::printf("flat %-12s GPU vs CPU PSNR %.1f dB\n", render::to_string(mode).c_str(), db);
  }
}

TEST(FlatRender, ChunkedDrawsAreSeamless) {
  render::Renderer& whole = cylinder_renderer(Backend::kAuto);
  COLONFLAT_REQUIRE_GPU(whole);
  const auto chunked = chunked_cylinder_renderer(64);
  FlatRequest req;
  req.u1 = kW;
  req.v1 = kH;
  req.width = 150;  // 3 × 3 chunks, the last ones partial
  req.height = 190;
  const RgbaImage a = whole.render_flat(req), b = chunked->render_flat(req);
  EXPECT_GE(psnr(a, b), 50.0);
}

TEST(FlatRender, RegionAtTheRectangleEdgesIsAccepted) {
  render::Renderer& r = cylinder_renderer(Backend::kCpu);
  FlatRequest req;
  req.u0 = kW - 5;
  req.u1 = kW;
  req.v0 = 0;
  req.v1 = 5;
  req.width = req.height = 8;
  EXPECT_NO_THROW((void)r.render_flat(req));
}

}  // namespace
}  // namespace colonflat::testing
