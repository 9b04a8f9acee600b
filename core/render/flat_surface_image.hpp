#pragma once
// Internal to the render stage: the flat mesh's wall point p and camera arc length s sampled on a
// regular grid over the rectangle (a "geometry image"), for coarse flat requests. A 256² tile of
// the colon's whole width covers ~70 000 triangles, most smaller than a pixel; rasterising them
// was most of such a tile's time on llvmpipe (28 of 40 ms, serial). A pixel at least one grid
// spacing across reads p and s from the grid by bilinear interpolation instead (GL_LINEAR on the
// GPU, sample_flat_surface on the CPU): the grid is finer than the mesh (0.25 mm against ~0.65 mm
// edges), and p only says where the wall search starts, so the image is the same wall.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "core/render/render_request.hpp"
#include "core/render/render_scene.hpp"

namespace colonflat::render::detail {

class UvGrid;

/// The grid's spacing, mm; coarser only where the rectangle would need more than
/// kFlatSurfaceMaxNodes nodes along a side (a texture's side on every GL 4.5 device).
inline constexpr double kFlatSurfaceSpacingMm = 0.25;
inline constexpr int kFlatSurfaceMaxNodes = 8192;

struct FlatSurfaceImage {
  int nu = 0, nv = 0;  ///< nodes along u and v, ≥ 2 each: node (i, j) at (i W/(nu−1), j H/(nv−1))
  double width_mm = 0, height_mm = 0;
  std::vector<std::array<float, 4>> p_s;  ///< nu · nv, u fastest: p (LPS mm) and s (mm)
  /// nu · nv: 1 where a face of the mesh lies under the node. An uncovered node holds the p and
  /// s of a covered neighbour, so that interpolation next to the mesh's edge stays on the wall.
  std::vector<float> covered;
  [[nodiscard]] double spacing_mm() const {
    return std::max(width_mm / (nu - 1), height_mm / (nv - 1));
  }
};

/// Samples `mesh` (indexed by `grid`, built from it) at the nodes. Shapes: as FlatSurfaceImage.
[[nodiscard]] FlatSurfaceImage make_flat_surface_image(const FlatMesh& mesh, const UvGrid& grid);

/// Whether a flat request reads p and s from the surface image (both ray casters decide alike):
/// its pixels are at least one grid spacing across, and it shows no per-vertex overlay.
[[nodiscard]] bool reads_flat_surface_image(const FlatSurfaceImage& image, const FlatRequest& r);

/// p and s at (u, v) ∈ [0, W] × [0, H] by bilinear interpolation between the nodes, as GL_LINEAR
/// filters the texture (clamped at the edges); false where the interpolated coverage is below ½.
bool sample_flat_surface(const FlatSurfaceImage& image, double u, double v, Eigen::Vector3f& p,
                         float& s);

}  // namespace colonflat::render::detail
