// The endoluminal perspective view on the procedural cylinder: geometry of the first hit, the
// fold hiding a bump (which the flattened view shows), the target mark, and the GPU held to the
// CPU reference.
#include <gtest/gtest.h>

#include <algorithm>

#include "tests/core/render/render_test_support.hpp"

namespace colonflat::testing {
namespace {

using render::Backend;
using render::EndoluminalImage;
using render::EndoluminalRequest;
using render::RenderMode;

const CylinderSpec kSpec;

float depth_at(const EndoluminalImage& im, int x, int y) {
  return im.depth_mm[size_t(y) * im.image.width + x];
}

// A view from the axis at height z looking at a bump's apex (the bump facing the camera).
EndoluminalRequest facing(const Bump& b, int size = 128) {
  EndoluminalRequest r;
  r.camera_lps = {0, 0, b.z_mm};
  r.target_lps = cylinder_point(kSpec.radius_mm - b.radius_mm, b.angle_deg, b.z_mm);
  r.fov_deg = 60;
  r.width = r.height = size;
  r.mark_target = false;
  return r;
}

// Looking down the tube from z = 40 (the fold at z = 80, bump 2 behind it).
EndoluminalRequest down_the_tube(int size = 160) {
  EndoluminalRequest r;
  r.camera_lps = {0, 0, 40};
  r.target_lps = {0, 0, 120};
  r.fov_deg = 100;
  r.width = r.height = size;
  r.mark_target = false;
  return r;
}

class EndoluminalBothBackends : public ::testing::TestWithParam<Backend> {
 protected:
  render::Renderer& renderer() { return cylinder_renderer(GetParam()); }
  bool gpu() const { return GetParam() != Backend::kCpu; }
};

TEST_P(EndoluminalBothBackends, BumpFacingTheCameraIsAtTheImageCentre) {
  render::Renderer& r = renderer();
  if (gpu()) COLONFLAT_REQUIRE_GPU(r);
  const Bump& b = kSpec.bumps[0];
  const EndoluminalImage im = r.render_endoluminal(facing(b));
  dump_image(std::string("endo_facing_bump_") + (gpu() ? "gpu" : "cpu"), im.image);
  // The apex is R − ρ from the axis; the plain wall R.
  EXPECT_NEAR(depth_at(im, 64, 64), kSpec.radius_mm - b.radius_mm, 0.3);
  // The pixels nearer than the wall form a blob centred on the image centre.
  double sx = 0, sy = 0;
  int n = 0;
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x)
      if (depth_at(im, x, y) < kSpec.radius_mm - 1.0) sx += x + 0.5, sy += y + 0.5, ++n;
  ASSERT_GT(n, 50);
  EXPECT_NEAR(sx / n, 64.0, 2.0);
  EXPECT_NEAR(sy / n, 64.0, 2.0);
  // Control: the same view where the wall is plain.
  EndoluminalRequest plain = facing(b);
  plain.camera_lps.z() = plain.target_lps.z() = 42;
  EXPECT_NEAR(depth_at(r.render_endoluminal(plain), 64, 64), kSpec.radius_mm, 0.3);
}

TEST_P(EndoluminalBothBackends, FoldHidesTheBumpBehindIt) {
  render::Renderer& r = renderer();
  if (gpu()) COLONFLAT_REQUIRE_GPU(r);
  const Bump& hidden = kSpec.bumps[2];
  const EndoluminalRequest req = down_the_tube();
  const EndoluminalImage im = r.render_endoluminal(req);
  dump_image(std::string("endo_down_the_tube_") + (gpu() ? "gpu" : "cpu"), im.image);
  // The bump's point facing the camera (where the ray meets its sphere head-on).
  const Eigen::Vector3d centre = cylinder_point(kSpec.radius_mm, hidden.angle_deg, hidden.z_mm);
  const Eigen::Vector3d facing_point =
      centre + hidden.radius_mm * (req.camera_lps - centre).normalized();
  Eigen::Vector2d px;
  ASSERT_TRUE(render::project_to_image(req, facing_point, px));
  const double bump_distance = (facing_point - req.camera_lps).norm();
  // What the pixel sees is the fold, well in front of the bump.
  const float seen = depth_at(im, int(px.x()), int(px.y()));
  EXPECT_LT(seen, bump_distance - 3.0);

  // Without the fold the same pixel sees the bump.
  CylinderSpec open = kSpec;
  open.fold = false;
  render::RendererOptions options;
  options.software_cpu_from_mm_per_pixel = 0;  // hold the GPU path itself to the CPU
  options.backend = GetParam();
  render::Renderer unfolded(options);
  unfolded.set_scene(make_cylinder_scene(open));
  const EndoluminalImage im2 = unfolded.render_endoluminal(req);
  EXPECT_NEAR(depth_at(im2, int(px.x()), int(px.y())), bump_distance, 0.5);
}

TEST_P(EndoluminalBothBackends, RaysLeavingTheVolumeGetTheBackground) {
  render::Renderer& r = renderer();
  if (gpu()) COLONFLAT_REQUIRE_GPU(r);
  EndoluminalRequest req;
  req.camera_lps = {0, 0, 100};
  req.target_lps = {0, 0, 200};  // out of the open end of the tube
  req.fov_deg = 30;
  req.width = req.height = 64;
  req.mark_target = false;
  const EndoluminalImage im = r.render_endoluminal(req);
  EXPECT_TRUE(std::isinf(depth_at(im, 32, 32)));
  const uint8_t* centre = im.image.at(32, 32);
  EXPECT_EQ(centre[0] + centre[1] + centre[2], 0);  // the default background is black
  EXPECT_EQ(centre[3], 255);
}

TEST_P(EndoluminalBothBackends, MarksTheTarget) {
  render::Renderer& r = renderer();
  if (gpu()) COLONFLAT_REQUIRE_GPU(r);
  EndoluminalRequest req = facing(kSpec.bumps[0], 200);
  req.mark_target = true;
  const EndoluminalImage marked = r.render_endoluminal(req);
  dump_image(std::string("endo_marked_") + (gpu() ? "gpu" : "cpu"), marked.image);
  // The ring (radius max(6, 200 / 40) = 6 px) is yellow; the centre keeps the wall colour.
  const uint8_t* ring = marked.image.at(100 + 6, 100);
  EXPECT_EQ(ring[0], 255);
  EXPECT_EQ(ring[1], 220);
  EXPECT_EQ(ring[2], 0);
  req.mark_target = false;
  const EndoluminalImage plain = r.render_endoluminal(req);
  EXPECT_NE(plain.image.at(106, 100)[2], 0);
  EXPECT_EQ(std::vector<uint8_t>(marked.image.at(100, 100), marked.image.at(100, 100) + 4),
            std::vector<uint8_t>(plain.image.at(100, 100), plain.image.at(100, 100) + 4));
}

INSTANTIATE_TEST_SUITE_P(Backends, EndoluminalBothBackends, kBothBackends, backend_name);

TEST(Endoluminal, GpuMatchesCpuInEveryMode) {
  render::Renderer& gpu = cylinder_renderer(Backend::kAuto);
  COLONFLAT_REQUIRE_GPU(gpu);
  render::Renderer& cpu = cylinder_renderer(Backend::kCpu);
  for (const RenderMode mode :
       {RenderMode::kEndoluminal, RenderMode::kTranslucent, RenderMode::kCurvature}) {
    SCOPED_TRACE(render::to_string(mode));
    EndoluminalRequest req = down_the_tube(192);
    req.mode = mode;
    req.mark_target = true;
    const EndoluminalImage g = gpu.render_endoluminal(req), c = cpu.render_endoluminal(req);
    dump_image("endo_" + render::to_string(mode), g.image);
    const double db = psnr(g.image, c.image);
    EXPECT_GE(db, 35.0);
    std::vector<float> diff;
    for (size_t i = 0; i < g.depth_mm.size(); ++i)
      if (std::isfinite(g.depth_mm[i]) && std::isfinite(c.depth_mm[i]))
        diff.push_back(std::abs(g.depth_mm[i] - c.depth_mm[i]));
    ASSERT_FALSE(diff.empty());
    std::nth_element(diff.begin(), diff.begin() + diff.size() / 2, diff.end());
    EXPECT_LT(diff[diff.size() / 2], 0.01f);
    std::printf("endoluminal %-12s GPU vs CPU PSNR %.1f dB\n", render::to_string(mode).c_str(), db);
  }
}

}  // namespace
}  // namespace colonflat::testing
