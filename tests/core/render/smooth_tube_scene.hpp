#pragma once
// The render fidelity yardstick's scene: phantom::make_smooth_tube_volume's CT with the tube's
// exact flat map (u = R·θ around, v = s along; the camera of every vertex on the centerline at
// its own s), and the views the yardstick measures. Shared by the fidelity tests and
// bench/bench_fidelity.
#include <cmath>
#include <memory>
#include <numbers>

#include "core/phantom/smooth_tube.hpp"
#include "core/render/image_quality.hpp"
#include "core/render/renderer.hpp"
#include "tests/core/render/grid_faces.hpp"

namespace colonflat::testing {

inline std::shared_ptr<render::RenderScene> make_smooth_tube_scene(
    const phantom::SmoothTubeSpec& spec) {
  auto scene = std::make_shared<render::RenderScene>();
  scene->ct = std::make_shared<Volume>(phantom::make_smooth_tube_volume(spec));
  render::FlatMesh& m = scene->mesh;
  const int cols = 192;
  const int rows = int(std::round(spec.length_mm)) + 1;  // a ring every mm
  m.width_mm = 2 * std::numbers::pi * spec.radius_mm;
  m.height_mm = spec.length_mm;
  m.positions.resize((cols + 1) * rows, 3);
  m.uv.resize((cols + 1) * rows, 2);
  m.camera_s.resize((cols + 1) * rows);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c <= cols; ++c) {
      const int i = r * (cols + 1) + c;
      const double s = spec.length_mm * r / (rows - 1), theta = 2 * std::numbers::pi * c / cols;
      m.positions.row(i) = phantom::smooth_tube_wall_point(spec, s, theta).cast<float>();
      m.uv.row(i) << float(m.width_mm * c / cols), float(s);
      m.camera_s[i] = float(s);
    }
  m.faces = grid_faces(rows, cols);
  const int path = int(std::floor(spec.length_mm)) + 1;
  scene->camera_path.resize(path, 3);
  for (int s = 0; s < path; ++s)
    scene->camera_path.row(s) = phantom::smooth_tube_centerline(spec, s).cast<float>();
  return scene;
}

/// The flattened image at the clinical full resolution (a 1.28 m colon over
/// render::kFlatFullHeight rows: 0.078 mm a pixel), a 40 × 40 mm window centred at (u, v).
inline render::FlatRequest smooth_tube_flat_window(double u_mm, double v_mm, int size = 512) {
  const double half = 0.5 * size * (1280.0 / 16384.0);
  render::FlatRequest r;
  r.u0 = u_mm - half, r.u1 = u_mm + half;
  r.v0 = v_mm - half, r.v1 = v_mm + half;
  r.width = r.height = size;
  return r;
}

/// A 512² endoluminal view from the centerline at s (fov 60°) looking at the outer wall of the
/// bend 15 mm ahead: near wall and wall at grazing incidence up to ~80 mm away, but not the
/// tube's closed far end (whose bright cap and rim are true high-frequency shading).
inline render::EndoluminalRequest smooth_tube_endoluminal(const phantom::SmoothTubeSpec& spec,
                                                          double s_mm, int size = 512) {
  render::EndoluminalRequest r;
  r.camera_lps = phantom::smooth_tube_centerline(spec, s_mm);
  r.target_lps = phantom::smooth_tube_wall_point(spec, s_mm + 15, std::numbers::pi);
  r.fov_deg = 60;
  r.width = r.height = size;
  r.mark_target = false;
  return r;
}

}  // namespace colonflat::testing
