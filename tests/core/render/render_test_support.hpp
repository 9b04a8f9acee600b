#pragma once
// The render tests' procedural scene and image helpers.
//
// The scene: a straight cylindrical lumen along LPS z (radius R = 15 mm, 120 mm long; air
// −1000 HU inside, wall +40 HU outside, blurred by a Gaussian of σ = 0.8 mm across the wall),
// with small spherical bumps (polyps, +40 HU) centred on the wall at known angles and heights,
// and a ring-shaped fold (a rounded plate protruding 8 mm inwards) in front of one bump. The
// voxel grid is rotated about z and anisotropic, to exercise the LPS geometry.
// Its exact flat map: the triangulated cylinder at radius R with u = R·θ, v = z; the camera path
// runs along the axis, c(s) = (0, 0, s), and every vertex's camera is the one at its height.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <vector>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/render/image_encoding.hpp"
#include "core/render/renderer.hpp"
#include "tests/core/render/grid_faces.hpp"

namespace colonflat::testing {

struct Bump {
  double angle_deg = 0;  ///< θ around the axis, from LPS +x towards +y
  double z_mm = 0;       ///< height along the axis (= v)
  double radius_mm = 3;  ///< the sphere, centred on the wall: it protrudes radius_mm
};

struct CylinderSpec {
  double radius_mm = 15;
  double length_mm = 120;
  double blur_mm = 0.8;
  double air_hu = -1000, wall_hu = 40;
  std::vector<Bump> bumps{{90, 30, 3}, {210, 50, 2.5}, {330, 85, 3}, {30, 62, 1.2}};
  bool fold = true;
  double fold_z_mm = 80;     ///< the fold ring's plane: bump 2 lies 5 mm behind it
  double fold_depth_mm = 8;  ///< protrusion from the wall towards the axis
  double fold_half_thickness_mm = 1.5;
  Eigen::Vector3d spacing{0.75, 0.75, 1.0};
  double grid_rotation_deg = 30;  ///< of the voxel grid about z
  int mesh_columns = 96;          ///< around
  double mesh_row_mm = 1.0;       ///< along
};

inline constexpr double kPi = std::numbers::pi;

/// LPS point on the wall of the tube (radius r) at angle θ and height z.
inline Eigen::Vector3d cylinder_point(double r, double angle_deg, double z) {
  const double t = angle_deg * kPi / 180.0;
  return {r * std::cos(t), r * std::sin(t), z};
}

/// Signed distance (mm) to the solid wall (bumps and fold included): positive in the air.
inline double wall_distance(const CylinderSpec& spec, const Eigen::Vector3d& p) {
  const double r = std::hypot(p.x(), p.y());
  double d = spec.radius_mm - r;
  for (const Bump& b : spec.bumps)
    d = std::min(d, (p - cylinder_point(spec.radius_mm, b.angle_deg, b.z_mm)).norm() - b.radius_mm);
  if (spec.fold) {  // distance in the (r, z) half-plane to a radial segment, less its thickness
    const double inner = spec.radius_mm - spec.fold_depth_mm;
    const double dr = r < inner ? inner - r : 0.0;
    d = std::min(d, std::hypot(dr, p.z() - spec.fold_z_mm) - spec.fold_half_thickness_mm);
  }
  return d;
}

inline std::shared_ptr<Volume> make_cylinder_volume(const CylinderSpec& spec) {
  VolumeGeometry g;
  const double half = spec.radius_mm + 6.0;
  g.spacing = spec.spacing;
  g.dims = {int64_t(std::ceil(2 * half / g.spacing.x())) + 1,
            int64_t(std::ceil(2 * half / g.spacing.y())) + 1,
            int64_t(std::floor(spec.length_mm / g.spacing.z())) + 1};
  g.direction = Eigen::AngleAxisd(spec.grid_rotation_deg * kPi / 180.0, Eigen::Vector3d::UnitZ())
                    .toRotationMatrix();
  // The grid's centre column lies on the axis; slice 0 at z = 0.
  const Eigen::Vector3d centre_index((g.dims[0] - 1) / 2.0, (g.dims[1] - 1) / 2.0, 0.0);
  g.origin = -g.direction * spec.spacing.cwiseProduct(centre_index);
  auto ct = std::make_shared<Volume>(g, int16_t(0));
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i) {
        const double d = wall_distance(spec, g.index_to_lps(Eigen::Vector3d(i, j, k)));
        const double tissue = 0.5 * std::erfc(d / (spec.blur_mm * std::numbers::sqrt2));
        ct->at(i, j, k) = clamp_to_int16(spec.air_hu + (spec.wall_hu - spec.air_hu) * tissue);
      }
  return ct;
}

/// The exact flat map of the tube (bumps and fold are not in the mesh: the wall search finds
/// them), with two per-vertex scalars for the distortion overlay.
inline render::FlatMesh make_cylinder_mesh(const CylinderSpec& spec) {
  render::FlatMesh m;
  const int cols = spec.mesh_columns;
  const int rows = int(std::round(spec.length_mm / spec.mesh_row_mm)) + 1;
  const int n = (cols + 1) * rows;  // the seam column is duplicated (u = 0 and u = W)
  m.width_mm = 2 * kPi * spec.radius_mm;
  m.height_mm = spec.length_mm;
  m.positions.resize(n, 3);
  m.uv.resize(n, 2);
  m.camera_s.resize(n);
  Eigen::VectorXf log_area(n), k(n);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c <= cols; ++c) {
      const int i = r * (cols + 1) + c;
      const double angle = 360.0 * c / cols, z = spec.length_mm * r / (rows - 1);
      m.positions.row(i) = cylinder_point(spec.radius_mm, angle, z).cast<float>();
      m.uv.row(i) << float(m.width_mm * c / cols), float(z);
      m.camera_s[i] = float(z);
      log_area[i] = float(0.3 * std::sin(angle * kPi / 180.0));
      k[i] = float(1.0 + 0.2 * z / spec.length_mm);
    }
  m.faces = grid_faces(rows, cols);
  m.scalars["log_area"] = log_area;
  m.scalars["K"] = k;
  return m;
}

inline std::shared_ptr<render::RenderScene> make_cylinder_scene(const CylinderSpec& spec = {}) {
  auto scene = std::make_shared<render::RenderScene>();
  scene->ct = make_cylinder_volume(spec);
  scene->mesh = make_cylinder_mesh(spec);
  const int n = int(std::floor(spec.length_mm)) + 1;
  scene->camera_path.resize(n, 3);
  for (int s = 0; s < n; ++s) scene->camera_path.row(s) << 0.0f, 0.0f, float(s);
  return scene;
}

/// (u, v) of a bump's centre in the flat rectangle.
inline Eigen::Vector2d bump_uv(const CylinderSpec& spec, const Bump& b) {
  return {spec.radius_mm * b.angle_deg * kPi / 180.0, b.z_mm};
}

/// The default cylinder scene, built once per test process.
inline std::shared_ptr<const render::RenderScene> default_cylinder_scene() {
  static const std::shared_ptr<const render::RenderScene> scene = make_cylinder_scene();
  return scene;
}

/// A renderer on the default cylinder scene, made once per test process and backend: kCpu, or
/// kAuto (the GPU where EGL starts; tests check backend() and skip otherwise).
inline render::Renderer& cylinder_renderer(render::Backend backend) {
  auto make = [](render::Backend b) {
    render::RendererOptions options;
    options.software_cpu_from_mm_per_pixel = 0;  // hold the GPU path itself to the CPU
    options.backend = b;
    auto r = std::make_unique<render::Renderer>(options);
    r->set_scene(default_cylinder_scene());
    return r;
  };
  if (backend == render::Backend::kCpu) {
    static const std::unique_ptr<render::Renderer> cpu = make(render::Backend::kCpu);
    return *cpu;
  }
  static const std::unique_ptr<render::Renderer> gpu = make(render::Backend::kAuto);
  return *gpu;
}

/// A GPU (kAuto) renderer on a fresh default cylinder scene that draws in chunks of at most
/// chunk_px pixels a side, the GPU path itself (no coarse tiles on the CPU).
inline std::unique_ptr<render::Renderer> chunked_cylinder_renderer(int chunk_px) {
  render::RendererOptions options;
  options.software_cpu_from_mm_per_pixel = 0;
  options.max_chunk_px = chunk_px;
  auto r = std::make_unique<render::Renderer>(options);
  r->set_scene(make_cylinder_scene());
  return r;
}

// --- image measures ---------------------------------------------------------------------------

inline double luma(const render::RgbaImage& im, int x, int y) {
  const uint8_t* p = im.at(x, y);
  return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

/// PSNR (dB) over the RGB channels; +inf for identical images.
inline double psnr(const render::RgbaImage& a, const render::RgbaImage& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  double se = 0;
  size_t n = 0;
  for (size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i) {
    if (i % 4 == 3) continue;
    const double d = double(a.pixels[i]) - double(b.pixels[i]);
    se += d * d;
    ++n;
  }
  if (se == 0) return INFINITY;
  return 10.0 * std::log10(255.0 * 255.0 / (se / double(n)));
}

/// Mean luma over the pixels whose centres lie within `radius` pixels of (cx, cy), and beyond
/// `inner` pixels.
inline double mean_luma_in(const render::RgbaImage& im, double cx, double cy, double radius,
                           double inner = -1) {
  double sum = 0;
  int n = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
      if (d > radius || d <= inner) continue;
      sum += luma(im, x, y);
      ++n;
    }
  return n ? sum / n : 0;
}

/// Mean absolute luma difference of a disc to the ring around it.
inline double mean_abs_luma_deviation(const render::RgbaImage& im, double cx, double cy,
                                      double radius, double reference) {
  double sum = 0;
  int n = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      if (std::hypot(x + 0.5 - cx, y + 0.5 - cy) > radius) continue;
      sum += std::abs(luma(im, x, y) - reference);
      ++n;
    }
  return n ? sum / n : 0;
}

/// Bilinear magnification by an integer factor (pixel centres aligned), as a viewer would.
inline render::RgbaImage upscale_bilinear(const render::RgbaImage& im, int f) {
  render::RgbaImage out(im.width * f, im.height * f);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const double sx = std::clamp((x + 0.5) / f - 0.5, 0.0, im.width - 1.0);
      const double sy = std::clamp((y + 0.5) / f - 0.5, 0.0, im.height - 1.0);
      const int x0 = std::min(int(sx), im.width - 2 < 0 ? 0 : im.width - 2);
      const int y0 = std::min(int(sy), im.height - 2 < 0 ? 0 : im.height - 2);
      const int x1 = std::min(x0 + 1, im.width - 1), y1 = std::min(y0 + 1, im.height - 1);
      const double wx = sx - x0, wy = sy - y0;
      for (int c = 0; c < 4; ++c) {
        const double top = im.at(x0, y0)[c] * (1 - wx) + im.at(x1, y0)[c] * wx;
        const double bottom = im.at(x0, y1)[c] * (1 - wx) + im.at(x1, y1)[c] * wx;
        out.at(x, y)[c] = uint8_t(std::lround(top * (1 - wy) + bottom * wy));
      }
    }
  return out;
}

/// Mean squared luma of what an f× box-down / bilinear-up round trip removes: the detail finer
/// than a 1/f-resolution image can hold.
inline double fine_detail_energy(const render::RgbaImage& im, int f) {
  render::RgbaImage down(im.width / f, im.height / f);
  for (int y = 0; y < down.height; ++y)
    for (int x = 0; x < down.width; ++x)
      for (int c = 0; c < 4; ++c) {
        double sum = 0;
        for (int j = 0; j < f; ++j)
          for (int i = 0; i < f; ++i) sum += im.at(x * f + i, y * f + j)[c];
        down.at(x, y)[c] = uint8_t(std::lround(sum / (f * f)));
      }
  const render::RgbaImage back = upscale_bilinear(down, f);
  double se = 0;
  for (int y = 0; y < back.height; ++y)
    for (int x = 0; x < back.width; ++x) se += std::pow(luma(im, x, y) - luma(back, x, y), 2);
  return se / (double(back.width) * back.height);
}

/// Writes `image` as DIR/name.png when $COLONFLAT_RENDER_TEST_DUMP names a directory DIR
/// (for looking at what a test saw); does nothing otherwise.
inline void dump_image(const std::string& name, const render::RgbaImage& image) {
  const char* dir = std::getenv("COLONFLAT_RENDER_TEST_DUMP");
  if (!dir || !*dir) return;
  std::filesystem::create_directories(dir);
  const std::vector<uint8_t> png = render::encode_image(image, render::ImageFormat::kPng);
  std::ofstream(std::filesystem::path(dir) / (name + ".png"), std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
}

/// Both backends as a test parameter, named Cpu and Gpu:
/// INSTANTIATE_TEST_SUITE_P(Backends, Suite, kBothBackends, backend_name).
inline const auto kBothBackends = ::testing::Values(render::Backend::kCpu, render::Backend::kAuto);
inline std::string backend_name(const ::testing::TestParamInfo<render::Backend>& info) {
  return info.param == render::Backend::kCpu ? "Cpu" : "Gpu";
}

#define COLONFLAT_REQUIRE_GPU(renderer)                           \
  if ((renderer).backend() != ::colonflat::render::Backend::kGpu) \
  GTEST_SKIP() << "no GPU (EGL) renderer in this environment: " << (renderer).fallback_reason()

}  // namespace colonflat::testing
