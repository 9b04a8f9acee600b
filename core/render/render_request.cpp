#include "core/render/render_request.hpp"

#include <cmath>
#include <sstream>

#include "core/common/errors.hpp"
#include "core/render/renderer.hpp"

namespace colonflat::render {
namespace {

[[noreturn]] void reject(const std::string& what) {
  throw InvalidInputError("render request: " + what);
}

std::string str(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

void check_output_size(int width, int height, const ImageLimits& limits) {
  const std::string size = std::to_string(width) + "×" + std::to_string(height);
  if (width < 1 || height < 1) reject("the output size " + size + " is empty");
  if (width > limits.max_side || height > limits.max_side)
    reject("the output size " + size + " exceeds " + std::to_string(limits.max_side) +
           " pixels per side");
  if (int64_t(width) * height > limits.max_pixels)
    reject("the output size " + size + " exceeds " + std::to_string(limits.max_pixels) + " pixels");
}

void check_range(float value, float lo, float hi, const std::string& name) {
  if (!(value >= lo && value <= hi))
    reject("shading." + name + " = " + str(value) + " is outside [" + str(lo) + ", " + str(hi) +
           "]");
}

void check_steps(float extent_mm, float step_mm, const std::string& name) {
  // Bounds the per-pixel loop counts: a GPU watchdog must never see a runaway shader.
  if (extent_mm / step_mm > 1024.0f)
    reject(name + " needs " + str(std::ceil(extent_mm / step_mm)) + " steps (at most 1024)");
}

void validate_shading(const ShadingOptions& s) {
  check_range(s.wall_threshold_hu, -1024, 3071, "wall_threshold_hu");
  check_range(s.search_back_mm, 0, 50, "search_back_mm");
  check_range(s.search_forward_mm, 0, 50, "search_forward_mm");
  check_range(s.search_back_max_mm, s.search_back_mm, 100, "search_back_max_mm");
  check_range(s.search_step_mm, 0.01f, 10, "search_step_mm");
  check_steps(s.search_back_mm + s.search_forward_mm, s.search_step_mm, "the search window");
  check_steps(s.search_back_max_mm, s.search_step_mm, "the back-up search");
  check_range(float(s.bisection_steps), 0, 16, "bisection_steps");
  check_range(s.gradient_step_mm, 0, 10, "gradient_step_mm");
  check_range(s.curvature_step_mm, 0, 10, "curvature_step_mm");
  for (const float k : {s.ambient, s.diffuse, s.specular}) check_range(k, 0, 4, "lighting");
  check_range(s.shininess, 0, 1000, "shininess");
  for (const auto& rgb : {s.tissue_rgb, s.tagged_rgb})
    for (const float c : rgb) check_range(c, 0, 1, "tissue colour");
  for (const float c : s.background) check_range(c, 0, 1, "background");
  check_range(s.tagged_hu, -1024, 3071, "tagged_hu");
  check_range(s.biopsy_depth_mm, 0.01f, 50, "biopsy_depth_mm");
  check_range(float(s.biopsy_samples), 1, 64, "biopsy_samples");
  check_range(s.biopsy_low_hu, -1024, 3071, "biopsy_low_hu");
  check_range(s.biopsy_high_hu, s.biopsy_low_hu + 1, 4096, "biopsy_high_hu");
  check_range(s.curvature_range_per_mm, 1e-4f, 100, "curvature_range_per_mm");
  if (!std::isfinite(s.overlay_low) || !std::isfinite(s.overlay_high) ||
      s.overlay_high < s.overlay_low)
    reject("shading.overlay_low/high must be finite with low ≤ high");
}

}  // namespace

std::string to_string(RenderMode mode) {
  switch (mode) {
    case RenderMode::kEndoluminal:
      return "endoluminal";
    case RenderMode::kTranslucent:
      return "translucent";
    case RenderMode::kCurvature:
      return "curvature";
    case RenderMode::kDistortion:
      return "distortion";
  }
  return "unknown";
}

RenderMode parse_render_mode(std::string_view name) {
  for (const RenderMode m : {RenderMode::kEndoluminal, RenderMode::kTranslucent,
                             RenderMode::kCurvature, RenderMode::kDistortion})
    if (name == to_string(m)) return m;
  reject("unknown mode \"" + std::string(name) +
         "\" (endoluminal, translucent, curvature or distortion)");
}

void validate_flat_request(const RenderScene& scene, const FlatRequest& r,
                           const ImageLimits& limits) {
  const double w = scene.mesh.width_mm, h = scene.mesh.height_mm;
  const std::string region =
      "[" + str(r.u0) + ", " + str(r.u1) + "] × [" + str(r.v0) + ", " + str(r.v1) + "] mm";
  if (!(std::isfinite(r.u0) && std::isfinite(r.u1) && std::isfinite(r.v0) && std::isfinite(r.v1)))
    reject("the region " + region + " is not finite");
  if (!(r.u0 < r.u1 && r.v0 < r.v1)) reject("the region " + region + " is empty");
  const double tol = 1e-6 * std::max(w, h);
  // u may reach a whole period past either side: the wall is periodic in u (the overlap band).
  if (r.u0 < -w - tol || r.v0 < -tol || r.u1 > 2 * w + tol || r.v1 > h + tol)
    reject("the region " + region + " is outside the rectangle [0, " + str(w) + "] × [0, " +
           str(h) + "] mm repeated once on either side in u ([" + str(-w) + ", " + str(2 * w) +
           "], the wall being periodic in u)");
  check_output_size(r.width, r.height, limits);
  validate_shading(r.shading);
  if (r.mode == RenderMode::kDistortion) {
    if (r.shading.overlay.empty()) reject("the distortion mode needs shading.overlay");
    if (!scene.mesh.scalars.contains(r.shading.overlay))
      reject("the scene has no per-vertex scalar \"" + r.shading.overlay + "\"");
  }
}

void validate_endoluminal_request(const EndoluminalRequest& r, const ImageLimits& limits) {
  if (!r.camera_lps.allFinite() || !r.target_lps.allFinite() || !r.up_lps.allFinite())
    reject("the camera, target and up vectors must be finite");
  if ((r.target_lps - r.camera_lps).norm() < 1e-3) reject("the target coincides with the camera");
  if (!(r.fov_deg > 0 && r.fov_deg < 170))
    reject("the field of view " + str(r.fov_deg) + "° is outside (0, 170)");
  if (r.mode == RenderMode::kDistortion)
    reject(
        "the distortion overlay lives on the flat mesh: the endoluminal view supports "
        "endoluminal, translucent and curvature");
  if (!(r.step_mm >= 0.05f && r.step_mm <= 10))
    reject("step_mm = " + str(r.step_mm) + " is outside [0.05, 10]");
  if (!(r.max_distance_mm > 0 && r.max_distance_mm <= 5000))
    reject("max_distance_mm = " + str(r.max_distance_mm) + " is outside (0, 5000]");
  if (r.max_distance_mm / r.step_mm > 20000)
    reject("max_distance_mm / step_mm exceeds 20000 steps");
  const Eigen::Vector3d forward = (r.target_lps - r.camera_lps).normalized();
  if (r.up_lps.norm() > 0 && r.up_lps.normalized().cross(forward).norm() < 1e-3)
    reject("the up vector is parallel to the viewing direction");
  check_output_size(r.width, r.height, limits);
  validate_shading(r.shading);
}

}  // namespace colonflat::render
