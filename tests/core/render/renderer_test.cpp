// The Renderer's life cycle: falling back to the CPU (and saying so), shader directory
// resolution, scene replacement, use from another thread, the one-off functions; and the
// scene indices both ray casters rely on.
#include "core/render/renderer.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <random>
#include <thread>

#include "core/common/errors.hpp"
#include "core/render/scene_index.hpp"
#include "tests/core/render/render_test_support.hpp"

namespace colonflat::testing {
namespace {

using render::Backend;
using render::FlatRequest;

FlatRequest small_flat() {
  FlatRequest r;
  r.u0 = 0, r.u1 = 60, r.v0 = 20, r.v1 = 100;
  r.width = 48;
  r.height = 64;
  return r;
}

TEST(Renderer, FallsBackToTheCpuAndSaysWhy) {
  render::RendererOptions options;
  options.software_cpu_from_mm_per_pixel = 0;  // hold the GPU path itself to the CPU
  options.shader_dir = "/nonexistent/colonflat-shaders";
  ::testing::internal::CaptureStderr();
  render::Renderer r(options);
  const std::string log = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(r.backend(), Backend::kCpu);
  EXPECT_NE(r.fallback_reason(), "");
  EXPECT_NE(log.find("CPU reference"), std::string::npos) << log;
  r.set_scene(make_cylinder_scene());
  EXPECT_GE(
      psnr(r.render_flat(small_flat()), cylinder_renderer(Backend::kCpu).render_flat(small_flat())),
      99.0);
  EXPECT_NE(r.device().find("CPU"), std::string::npos);
}

TEST(Renderer, GpuOnlyThrowsWhenTheGpuCannotStart) {
  render::RendererOptions options;
  options.software_cpu_from_mm_per_pixel = 0;  // hold the GPU path itself to the CPU
  options.backend = Backend::kGpu;
  options.shader_dir = "/nonexistent/colonflat-shaders";
  EXPECT_THROW(render::Renderer r(options), Error);
}

TEST(Renderer, ShaderDirectoryComesFromTheEnvironment) {
  render::Renderer& probe = cylinder_renderer(Backend::kAuto);
  COLONFLAT_REQUIRE_GPU(probe);
  ::setenv("COLONFLAT_SHADER_DIR", "/nonexistent/colonflat-shaders", 1);
  render::RendererOptions quiet;
  quiet.log_to_stderr = false;
  render::Renderer r(quiet);
  ::unsetenv("COLONFLAT_SHADER_DIR");
  EXPECT_EQ(r.backend(), Backend::kCpu);
  EXPECT_NE(r.fallback_reason().find("nonexistent"), std::string::npos) << r.fallback_reason();
  // The source tree's shaders/ (the compiled-in default) works.
  render::Renderer d(quiet);
  EXPECT_EQ(d.backend(), Backend::kGpu) << d.fallback_reason();
}

TEST(Renderer, ReportsItsDevice) {
  render::Renderer& r = cylinder_renderer(Backend::kAuto);
  COLONFLAT_REQUIRE_GPU(r);
  EXPECT_NE(r.device().find("OpenGL"), std::string::npos) << r.device();
  std::printf("GPU device: %s\n", r.device().c_str());
}

TEST(Renderer, RendersFromAnotherThread) {
  render::Renderer& r = cylinder_renderer(Backend::kAuto);
  COLONFLAT_REQUIRE_GPU(r);
  const render::RgbaImage here = r.render_flat(small_flat());
  render::RgbaImage there;
  std::thread worker([&] { there = r.render_flat(small_flat()); });  // binds EGL anew
  worker.join();
  EXPECT_EQ(r.backend(), Backend::kGpu);
  EXPECT_EQ(here.pixels, there.pixels);
}

TEST(Renderer, SetSceneReplacesTheScene) {
  for (const Backend b : {Backend::kCpu, Backend::kAuto}) {
    render::RendererOptions options;
    options.software_cpu_from_mm_per_pixel = 0;  // hold the GPU path itself to the CPU
    options.backend = b;
    render::Renderer r(options);
    if (b == Backend::kAuto) COLONFLAT_REQUIRE_GPU(r);
    CylinderSpec plain;
    plain.bumps.clear();
    plain.fold = false;
    r.set_scene(make_cylinder_scene(plain));
    const render::RgbaImage without = r.render_flat(small_flat());
    r.set_scene(make_cylinder_scene());
    const render::RgbaImage with = r.render_flat(small_flat());
    EXPECT_LT(psnr(without, with), 30.0) << "the bumps and fold should show";
    EXPECT_GE(psnr(with, cylinder_renderer(Backend::kCpu).render_flat(small_flat())), 35.0);
  }
}

// On llvmpipe with the CPU lane for coarse tiles on, coarse flat requests go to the CPU ray caster
// and fine ones stay on the GPU: the coarse tile is the CPU's, byte for byte, the fine one the
// GPU's.
TEST(Renderer, CoarseTilesOfASoftwareGpuRenderOnTheCpu) {
  render::RendererOptions options;
  options.software_cpu_from_mm_per_pixel = 0.2;  // off by default since the surface image
  render::Renderer r(options);
  COLONFLAT_REQUIRE_GPU(r);
  if (r.device().find("llvmpipe") == std::string::npos) GTEST_SKIP() << "a hardware GPU";
  r.set_scene(default_cylinder_scene());
  FlatRequest coarse = small_flat(), fine = small_flat();
  coarse.u0 = 0, coarse.u1 = 60, coarse.v0 = 10, coarse.v1 = 70, coarse.width = coarse.height = 64;
  fine.u0 = 10, fine.u1 = 14, fine.v0 = 20, fine.v1 = 24, fine.width = fine.height = 64;
  ASSERT_GE((coarse.u1 - coarse.u0) / coarse.width, options.software_cpu_from_mm_per_pixel);
  EXPECT_EQ(r.render_flat(coarse).pixels,
            cylinder_renderer(Backend::kCpu).render_flat(coarse).pixels);
  EXPECT_EQ(r.render_flat(fine).pixels, cylinder_renderer(Backend::kAuto).render_flat(fine).pixels);
  // The two ray casters differ at all (else the test above proves nothing) but only slightly.
  const render::RgbaImage cpu_fine = cylinder_renderer(Backend::kCpu).render_flat(fine);
  EXPECT_GE(psnr(r.render_flat(fine), cpu_fine), 35.0);
}

TEST(Renderer, OneOffFunctionsMatchTheRenderer) {
  const auto scene = make_cylinder_scene();
  const render::RgbaImage once = render::render_flat(*scene, small_flat(), Backend::kCpu);
  EXPECT_EQ(once.pixels, cylinder_renderer(Backend::kCpu).render_flat(small_flat()).pixels);
  render::EndoluminalRequest endo;
  endo.camera_lps = {0, 0, 20};
  endo.target_lps = {0, 0, 60};
  endo.width = endo.height = 32;
  const render::EndoluminalImage view = render::render_endoluminal(*scene, endo);
  EXPECT_EQ(view.image.width, 32);
  EXPECT_EQ(view.depth_mm.size(), 32u * 32u);
}

// --- scene indices ----------------------------------------------------------------------------

TEST(SceneIndex, UvGridListsEachOverlappingFaceOnce) {
  const render::FlatMesh mesh = make_cylinder_mesh(CylinderSpec{});
  const render::detail::UvGrid grid(mesh);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, mesh.width_mm), v(0, mesh.height_mm);
  std::vector<uint32_t> found;
  for (int trial = 0; trial < 20; ++trial) {
    double u0 = u(rng), u1 = u(rng), v0 = v(rng), v1 = v(rng);
    if (u0 > u1) std::swap(u0, u1);
    if (v0 > v1) std::swap(v0, v1);
    grid.faces_in_region(u0, u1, v0, v1, found);
    std::vector<uint32_t> expected;
    for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
      float lo_u = INFINITY, hi_u = -INFINITY, lo_v = INFINITY, hi_v = -INFINITY;
      for (int c = 0; c < 3; ++c) {
        lo_u = std::min(lo_u, mesh.uv(mesh.faces(f, c), 0));
        hi_u = std::max(hi_u, mesh.uv(mesh.faces(f, c), 0));
        lo_v = std::min(lo_v, mesh.uv(mesh.faces(f, c), 1));
        hi_v = std::max(hi_v, mesh.uv(mesh.faces(f, c), 1));
      }
      if (hi_u >= u0 && lo_u <= u1 && hi_v >= v0 && lo_v <= v1) expected.push_back(uint32_t(f));
    }
    std::sort(found.begin(), found.end());
    EXPECT_EQ(found, expected);
  }
}

TEST(SceneIndex, SkipDistancesAreChebyshevToTissue) {
  render::detail::BlockMax blocks;
  blocks.dims = {9, 7, 5};
  blocks.max.assign(9 * 7 * 5, -1000);
  blocks.max[(2 * 7 + 3) * 9 + 4] = 40;  // one tissue block at (4, 3, 2)
  const std::vector<uint8_t> d = render::detail::skip_distances(blocks, -500);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 9; ++i) {
        const int expected = std::max({std::abs(i - 4), std::abs(j - 3), std::abs(k - 2)});
        EXPECT_EQ(d[(k * 7 + j) * 9 + i], expected) << i << "," << j << "," << k;
      }
}

TEST(SceneIndex, BlockMaximaCoverTheTrilinearFootprint) {
  // A single tissue voxel just outside a block must still mark that block (the apron).
  VolumeGeometry g;
  g.dims = {12, 12, 12};
  Volume ct(g, int16_t(-1000));
  ct.at(4, 5, 5) = 40;  // first voxel of block 1 along i (blocks of 4)
  const render::detail::BlockMax b = render::detail::compute_block_max(ct, 4);
  const auto at = [&](int i, int j, int k) { return b.max[(k * 3 + j) * 3 + i]; };
  EXPECT_EQ(at(1, 1, 1), 40);
  EXPECT_EQ(at(0, 1, 1), 40) << "a sample at i ∈ (3, 4) reads voxel 4";
  EXPECT_EQ(at(2, 1, 1), -1000);
}

}  // namespace
}  // namespace colonflat::testing
