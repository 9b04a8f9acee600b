#include "core/render/ray_uniforms.hpp"

#include <cmath>
#include <numbers>

namespace colonflat::render::detail {
namespace {

Eigen::Vector3f rgb(const std::array<float, 3>& c) { return {c[0], c[1], c[2]}; }

// The camera's orthonormal frame; right = forward × up keeps the view unmirrored in LPS (a
// right-handed frame).
struct CameraBasis {
  Eigen::Vector3d forward, right, up;
  double tan_half = 1, aspect = 1;
};

CameraBasis camera_basis(const EndoluminalRequest& r) {
  CameraBasis b;
  b.forward = (r.target_lps - r.camera_lps).normalized();
  Eigen::Vector3d hint = r.up_lps;
  if (hint.norm() == 0) {  // anterior up, unless looking (nearly) along the anterior axis
    hint = Eigen::Vector3d(0, -1, 0);
    if (std::abs(b.forward.dot(hint)) > 0.95) hint = Eigen::Vector3d(0, 0, 1);
  }
  b.up = (hint - hint.dot(b.forward) * b.forward).normalized();
  b.right = b.forward.cross(b.up);
  b.tan_half = std::tan(r.fov_deg * std::numbers::pi / 360.0);
  b.aspect = double(r.width) / double(r.height);
  return b;
}

}  // namespace

ShadeUniforms make_shade_uniforms(const PreparedScene& scene, const ShadingOptions& s,
                                  RenderMode mode) {
  ShadeUniforms u;
  u.mode = mode;
  u.lps_to_tex = scene.frame.lps_to_tex;
  u.tex_size = scene.frame.dims;
  u.reconstruction = s.reconstruction == Reconstruction::kCubicBSpline ? 1 : 0;
  u.threshold = s.wall_threshold_hu;
  const float voxel = scene.frame.min_spacing_mm;
  u.gradient_step = s.gradient_step_mm > 0 ? s.gradient_step_mm : voxel;
  u.curvature_step = s.curvature_step_mm > 0 ? s.curvature_step_mm : 2 * voxel;
  u.bisection_steps = s.bisection_steps;
  u.ambient = s.ambient;
  u.diffuse = s.diffuse;
  u.specular = s.specular;
  u.shininess = s.shininess;
  u.tissue_rgb = rgb(s.tissue_rgb);
  u.tagged_rgb = rgb(s.tagged_rgb);
  u.tagged_hu = s.tagged_hu;
  u.biopsy_depth = s.biopsy_depth_mm;
  u.biopsy_samples = s.biopsy_samples;
  u.biopsy_hu = {s.biopsy_low_hu, s.biopsy_high_hu};
  u.curvature_range = s.curvature_range_per_mm;
  u.background = s.background;
  return u;
}

FlatUniforms make_flat_uniforms(const PreparedScene& scene, const FlatRequest& r) {
  const ShadingOptions& s = r.shading;
  FlatUniforms u;
  u.search_back = s.search_back_mm;
  u.search_step = s.search_step_mm;
  u.back_steps = int(std::ceil((s.search_back_max_mm - s.search_back_mm) / s.search_step_mm));
  u.forward_steps = int(std::ceil((s.search_back_mm + s.search_forward_mm) / s.search_step_mm));
  if (r.mode == RenderMode::kDistortion) {
    auto [lo, hi] = scene.scalar_range(s.overlay);
    if (s.overlay_low < s.overlay_high) lo = s.overlay_low, hi = s.overlay_high;
    u.overlay_map = {lo, hi > lo ? 1.0f / (hi - lo) : 0.0f};
  }
  return u;
}

EndoUniforms make_endo_uniforms(const EndoluminalRequest& r) {
  const CameraBasis b = camera_basis(r);
  EndoUniforms u;
  u.eye = r.camera_lps.cast<float>();
  u.forward = b.forward.cast<float>();
  u.right = (b.right * b.tan_half * b.aspect).cast<float>();
  u.up = (b.up * b.tan_half).cast<float>();
  u.size = {float(r.width), float(r.height)};
  u.step = r.step_mm;
  u.max_distance = r.max_distance_mm;
  // Every iteration advances by at least one step (skips advance further).
  u.max_iterations = int(std::ceil(r.max_distance_mm / r.step_mm)) + 2;
  return u;
}

bool project_to_pixel(const EndoluminalRequest& r, const Eigen::Vector3d& lps,
                      Eigen::Vector2d& pixel) {
  const CameraBasis b = camera_basis(r);
  const Eigen::Vector3d rel = lps - r.camera_lps;
  const double z = rel.dot(b.forward);
  if (z <= 1e-9) return false;
  const double sx = rel.dot(b.right) / (z * b.tan_half * b.aspect);
  const double sy = rel.dot(b.up) / (z * b.tan_half);
  // Inverse of the shaders' sx = 2 x / w − 1, sy = 1 − 2 y / h at pixel centres x, y.
  pixel = {(sx + 1.0) * r.width / 2.0, (1.0 - sy) * r.height / 2.0};
  return true;
}

}  // namespace colonflat::render::detail
