#pragma once
// Internal to the render stage: the ray cast's parameters resolved once per request, in the
// form both ray casters consume (the GPU as shader uniforms of the same names, the CPU
// reference directly), so the two cannot derive them differently.
#include <Eigen/Core>
#include <array>

#include "core/render/render_request.hpp"
#include "core/render/scene_index.hpp"

namespace colonflat::render::detail {

/// raycast_common.glsl's uniforms.
struct ShadeUniforms {
  RenderMode mode = RenderMode::kEndoluminal;
  Eigen::Matrix4f lps_to_tex = Eigen::Matrix4f::Identity();
  Eigen::Vector3f tex_size{1, 1, 1};  ///< the volume's texels along each axis
  int reconstruction = 1;             ///< Reconstruction: 0 trilinear, 1 cubic B-spline
  float threshold = -500;
  float gradient_step = 1;   ///< mm
  float curvature_step = 2;  ///< mm
  int bisection_steps = 4;
  float ambient = 0, diffuse = 0, specular = 0, shininess = 1;
  Eigen::Vector3f tissue_rgb{0, 0, 0}, tagged_rgb{0, 0, 0};
  float tagged_hu = 200;
  float biopsy_depth = 6;
  int biopsy_samples = 12;
  Eigen::Vector2f biopsy_hu{-300, 100};  ///< low, high
  float curvature_range = 0.15f;
  std::array<float, 4> background{0, 0, 0, 1};
};

/// flat_tile.frag.glsl's uniforms (besides the shading's).
struct FlatUniforms {
  float search_back = 2;  ///< mm
  float search_step = 0.5f;
  int back_steps = 0;
  int forward_steps = 0;
  Eigen::Vector2f overlay_map{0, 0};  ///< overlay → (overlay − x) · y ∈ [0, 1]
};

/// endoluminal.frag.glsl's camera and march uniforms.
struct EndoUniforms {
  Eigen::Vector3f eye{0, 0, 0};
  Eigen::Vector3f forward{0, 0, 1};
  Eigen::Vector3f right{1, 0, 0};  ///< scaled by tan(fov / 2) · aspect
  Eigen::Vector3f up{0, 1, 0};     ///< scaled by tan(fov / 2)
  Eigen::Vector2f size{1, 1};      ///< image pixels
  float step = 0.5f;
  float max_distance = 500;
  int max_iterations = 1;
};

ShadeUniforms make_shade_uniforms(const PreparedScene& scene, const ShadingOptions& shading,
                                  RenderMode mode);
FlatUniforms make_flat_uniforms(const PreparedScene& scene, const FlatRequest& request);
EndoUniforms make_endo_uniforms(const EndoluminalRequest& request);

/// Where `lps` lands in the endoluminal image (pixel coordinates, x right, y down, pixel centres
/// at + ½); false if it is behind the camera.
bool project_to_pixel(const EndoluminalRequest& request, const Eigen::Vector3d& lps,
                      Eigen::Vector2d& pixel);

/// The pixel (x, y) of a flat request's region: its (u, v) in mm.
inline Eigen::Vector2d flat_pixel_uv(const FlatRequest& r, int x, int y) {
  return {r.u0 + (x + 0.5) * (r.u1 - r.u0) / r.width, r.v0 + (y + 0.5) * (r.v1 - r.v0) / r.height};
}

}  // namespace colonflat::render::detail
