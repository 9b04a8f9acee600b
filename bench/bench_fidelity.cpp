// Render fidelity on the smooth analytic tube (phantom::make_smooth_tube_volume: oblique to a
// 1.4 × 1.4 × 2.0 mm grid, partial-volume blurred): the terrace energy (image_quality.hpp) of the
// flattened image at full resolution (40 × 40 mm windows at 0.078 mm a pixel) and of a 512²
// endoluminal view, for the trilinear reconstruction (the renderer before issue 13) and the
// cubic B-spline beside it, on the GPU path and the CPU reference, without and with 20 HU of
// noise; with the render times. Writes the images it measured as PNG into OUT_DIR if given
// (the before/after pictures of docs/).
//   build/bench/bench_fidelity [OUT_DIR]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "core/render/image_encoding.hpp"
#include "tests/core/render/smooth_tube_scene.hpp"

namespace {
using namespace colonflat;
using Clock = std::chrono::steady_clock;

std::filesystem::path out_dir;

void save(const std::string& name, const render::RgbaImage& image) {
  if (out_dir.empty()) return;
  std::filesystem::create_directories(out_dir);
  const auto png = render::encode_image(image, render::ImageFormat::kPng);
  std::ofstream(out_dir / (name + ".png"), std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
}

void row(const std::string& what, const render::TerraceEnergy& e, double ms) {
  std::printf("| %-44s | %6.3f %% | %6.3f %% | %8.1f ms |\n", what.c_str(), e.residual_percent,
              e.p99_percent, ms);
  std::fflush(stdout);
}

template <typename F>
double timed_ms(F&& f) {
  const auto start = Clock::now();
  f();
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void measure(render::Renderer& r, const phantom::SmoothTubeSpec& spec, const std::string& tag) {
  const double w = 2 * std::numbers::pi * spec.radius_mm;
  for (const auto recon :
       {render::Reconstruction::kTrilinear, render::Reconstruction::kCubicBSpline}) {
    const std::string name =
        tag + (recon == render::Reconstruction::kTrilinear ? "-trilinear" : "-cubic");
    render::FlatRequest flat = testing::smooth_tube_flat_window(0.5 * w, 50);
    flat.shading.reconstruction = recon;
    (void)r.render_flat(flat);  // first draw compiles
    render::RgbaImage im;
    const double flat_ms = timed_ms([&] { im = r.render_flat(flat); });
    save("flat-" + name, im);
    row("flat 512² " + name, render::terrace_energy(im, std::vector<uint8_t>(512 * 512, 1)),
        flat_ms);
    render::EndoluminalRequest endo = testing::smooth_tube_endoluminal(spec, 30);
    endo.shading.reconstruction = recon;
    render::EndoluminalImage view;
    const double endo_ms = timed_ms([&] { view = r.render_endoluminal(endo); });
    save("endo-" + name, view.image);
    row("endoluminal 512² " + name,
        render::terrace_energy(view.image, render::smooth_depth_mask(view.depth_mm, 512, 512)),
        endo_ms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1) out_dir = argv[1];
  std::printf("| %-44s | residual | p99 | render |\n|---|---|---|---|\n", "image");
  for (const double noise : {0.0, 20.0}) {
    phantom::SmoothTubeSpec spec;
    spec.noise_hu = noise;
    const auto scene = testing::make_smooth_tube_scene(spec);
    for (const auto backend : {render::Backend::kAuto, render::Backend::kCpu}) {
      render::RendererOptions options;
      options.backend = backend;
      render::Renderer r(options);
      r.set_scene(scene);
      const std::string tag = std::string(r.backend() == render::Backend::kGpu ? "gpu" : "cpu") +
                              (noise > 0 ? "-noisy" : "");
      measure(r, spec, tag);
    }
  }
  return 0;
}
