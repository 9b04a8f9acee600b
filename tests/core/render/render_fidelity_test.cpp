// The render fidelity yardstick: a smooth analytic tube, oblique to an anisotropic grid
// (1.4 × 1.4 × 2.0 mm) and partial-volume blurred, must render smooth. Its terrace energy (the
// luma left after a 12-pixel Gaussian low-pass, see image_quality.hpp) is held to ≤ 0.5 % of the
// mean luma (p99 ≤ 2 %) in the flattened image at full resolution and in a 512² endoluminal
// view, on both ray casters. The trilinear reconstruction (the renderer before the smooth one)
// is measured beside it and must fail the same targets, so the test can tell them apart.
#include <gtest/gtest.h>

#include <iomanip>
#include <iostream>

#include "tests/core/render/render_test_support.hpp"
#include "tests/core/render/smooth_tube_scene.hpp"

namespace colonflat::testing {
namespace {

using render::Backend;
using render::Reconstruction;
using render::TerraceEnergy;

constexpr double kResidualTarget = 0.5, kP99Target = 2.0;  // percent of the mean luma

const phantom::SmoothTubeSpec& tube() {
  static const phantom::SmoothTubeSpec spec;
  return spec;
}

render::Renderer& tube_renderer(Backend backend) {
  static auto scene = make_smooth_tube_scene(tube());
  auto make = [](Backend b) {
    render::RendererOptions options;
    options.software_cpu_from_mm_per_pixel = 0;  // hold the GPU path itself to the CPU
    options.backend = b;
    auto r = std::make_unique<render::Renderer>(options);
    r->set_scene(scene);
    return r;
  };
  if (backend == Backend::kCpu) {
    static const auto cpu = make(Backend::kCpu);
    return *cpu;
  }
  static const auto gpu = make(Backend::kAuto);
  return *gpu;
}

void report(const char* what, Reconstruction recon, const TerraceEnergy& e) {
  std::cout << std::fixed << std::setprecision(3) << what << " ["
            << (recon == Reconstruction::kTrilinear ? "trilinear" : "cubic B-spline")
            << "]: residual " << e.residual_percent << " %, p99 " << e.p99_percent << " % over "
            << e.pixels << " px (mean luma " << e.mean_luma << ")\n";
}

TerraceEnergy flat_terraces(render::Renderer& r, Reconstruction recon, double u, double v,
                            const std::string& name) {
  render::FlatRequest req = smooth_tube_flat_window(u, v);
  req.shading.reconstruction = recon;
  const render::RgbaImage im = r.render_flat(req);
  dump_image(name, im);
  return render::terrace_energy(im, std::vector<uint8_t>(size_t(im.width) * im.height, 1));
}

TerraceEnergy endo_terraces(render::Renderer& r, Reconstruction recon, double s,
                            const std::string& name) {
  render::EndoluminalRequest req = smooth_tube_endoluminal(tube(), s);
  req.shading.reconstruction = recon;
  const render::EndoluminalImage im = r.render_endoluminal(req);
  dump_image(name, im.image);
  return render::terrace_energy(
      im.image, render::smooth_depth_mask(im.depth_mm, im.image.width, im.image.height));
}

class TubeFidelity : public ::testing::TestWithParam<Backend> {
 protected:
  render::Renderer& renderer() { return tube_renderer(GetParam()); }
  std::string tag() const { return GetParam() == Backend::kCpu ? "cpu" : "gpu"; }
};

TEST_P(TubeFidelity, FlattenedImageOfASmoothTubeHasNoTerraces) {
  render::Renderer& r = renderer();
  if (GetParam() != Backend::kCpu) COLONFLAT_REQUIRE_GPU(r);
  const double w = 2 * kPi * tube().radius_mm;
  // Two windows: the outer side of the bend halfway along, the inner side further on.
  for (auto [u, v] : {std::pair{0.5 * w, 50.0}, {0.3 * w, 95.0}}) {
    const std::string at = "_u" + std::to_string(int(u)) + "_v" + std::to_string(int(v));
    const TerraceEnergy before =
        flat_terraces(r, Reconstruction::kTrilinear, u, v, "tube_flat_trilinear_" + tag() + at);
    const TerraceEnergy after =
        flat_terraces(r, Reconstruction::kCubicBSpline, u, v, "tube_flat_cubic_" + tag() + at);
    report(("flat " + tag() + at).c_str(), Reconstruction::kTrilinear, before);
    report(("flat " + tag() + at).c_str(), Reconstruction::kCubicBSpline, after);
    EXPECT_LE(after.residual_percent, kResidualTarget) << at;
    EXPECT_LE(after.p99_percent, kP99Target) << at;
    // The yardstick sees the terraces the trilinear reconstruction makes.
    EXPECT_GT(before.residual_percent, 2 * after.residual_percent) << at;
  }
}

TEST_P(TubeFidelity, EndoluminalViewOfASmoothTubeHasNoTerraces) {
  render::Renderer& r = renderer();
  if (GetParam() != Backend::kCpu) COLONFLAT_REQUIRE_GPU(r);
  const TerraceEnergy before =
      endo_terraces(r, Reconstruction::kTrilinear, 30, "tube_endo_trilinear_" + tag());
  const TerraceEnergy after =
      endo_terraces(r, Reconstruction::kCubicBSpline, 30, "tube_endo_cubic_" + tag());
  report(("endoluminal " + tag()).c_str(), Reconstruction::kTrilinear, before);
  report(("endoluminal " + tag()).c_str(), Reconstruction::kCubicBSpline, after);
  EXPECT_GT(after.pixels, 512 * 512 / 2);  // most of the view is measured
  EXPECT_LE(after.residual_percent, kResidualTarget);
  EXPECT_LE(after.p99_percent, kP99Target);
  EXPECT_GT(before.residual_percent, 2 * after.residual_percent);
}

INSTANTIATE_TEST_SUITE_P(Backends, TubeFidelity, kBothBackends, backend_name);

// With CT noise (20 HU), the image is not smooth, but the smooth reconstruction must not make it
// rougher than the trilinear one did: the numbers are printed for docs/BENCHMARKS.md.
TEST(TubeFidelityNoisy, SmoothReconstructionIsNoRougherOnANoisyTube) {
  phantom::SmoothTubeSpec spec = tube();
  spec.noise_hu = 20;
  auto scene = make_smooth_tube_scene(spec);
  render::RendererOptions options;
  options.software_cpu_from_mm_per_pixel = 0;  // hold the GPU path itself to the CPU
  options.backend = Backend::kCpu;
  render::Renderer r(options);
  r.set_scene(scene);
  const double w = 2 * kPi * spec.radius_mm;
  const TerraceEnergy before =
      flat_terraces(r, Reconstruction::kTrilinear, 0.5 * w, 50, "tube_noisy_flat_trilinear");
  const TerraceEnergy after =
      flat_terraces(r, Reconstruction::kCubicBSpline, 0.5 * w, 50, "tube_noisy_flat_cubic");
  report("flat noisy cpu", Reconstruction::kTrilinear, before);
  report("flat noisy cpu", Reconstruction::kCubicBSpline, after);
  EXPECT_LT(after.residual_percent, before.residual_percent);
}

}  // namespace
}  // namespace colonflat::testing
