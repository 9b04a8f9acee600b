#pragma once
// The outside overview: the whole colon surface seen from outside, as a radiologist keeps it
// beside the flattened image to see where along the colon the current location is and where
// the flattening cut runs. A CPU z-buffer rasterizer (no GL context, deterministic: every pixel
// is owned by one thread and takes the nearest face, ties to the lowest face index).
//
// Projection (orthographic): back = normalize(view_from_lps) points from the colon towards the
// viewer; up' = up_lps made orthogonal to it; right = up' × back. Image x runs along right,
// y along −up' (down). With the defaults (view from anterior, superior up) the patient is seen
// from the front: the patient's left (+x) on the image right. The vertices' projection onto
// (right, up') has a bounding box; it is centred in the image and scaled uniformly (square
// pixels) to fill width × height less a margin of kOverviewMargin · min(width, height) pixels on
// every side. A mesh with no extent in the view (a point) gets 1 mm for its extent.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "core/render/render_request.hpp"
#include "core/render/render_scene.hpp"

namespace colonflat::render {

/// Fraction of the image's smaller side left free on every side of the mesh.
inline constexpr double kOverviewMargin = 0.05;

struct OverviewRequest {
  int width = 768, height = 1024;  ///< output pixels, each in [1, 4096]
  /// Direction from the colon towards the viewer (LPS, any length > 0; default anterior: the
  /// patient seen from the front).
  Eigen::Vector3d view_from_lps{0, -1, 0};
  Eigen::Vector3d up_lps{0, 0, 1};  ///< image up (superior), not parallel to view_from_lps
  /// The current location (LPS mm): a red disk (radius 4 px, white rim to 5.5 px) on top.
  std::optional<Eigen::Vector3d> location_lps;
  /// The flattening's cut line, a polyline (LPS mm): yellow, 2 px wide, on top of the surface;
  /// dashed (5 px on, 5 off) where the surface hides it.
  std::vector<Eigen::Vector3d> cut_lps;
  /// Optional centerline polyline (LPS mm): cyan, 1 px, always drawn (it lies inside the colon).
  std::vector<Eigen::Vector3d> centerline_lps;
};

/// Renders the triangle mesh (vertices #V × 3, LPS mm; faces #F × 3 vertex indices, either
/// orientation, no connectivity required) with the projection above. Each pixel whose centre
/// a face covers takes the nearest face's colour: tissue pink (0.87, 0.58, 0.50) ·
/// (0.3 + 0.7 · |n · back|), n the unit normal at the pixel interpolated from the vertices'
/// normals (each the area-weighted mean of its faces' normals turned towards the viewer:
/// two-sided Lambert under a headlight, smooth across faces), alpha 255. Pixels no face covers are
/// transparent (0, 0, 0, 0). Marks follow in the order centerline, cut, location, projected with
/// the same transform (overview_pixel).
///
/// Throws InvalidInputError for no vertices or no faces, a non-finite vertex or mark, a face
/// index outside [0, #V), width or height outside [1, 4096], a view or up direction that is
/// zero, non-finite or (nearly) parallel to the other.
RgbaImage render_overview(const Points3f& vertices, const Faces& faces,
                          const OverviewRequest& request);

/// The continuous pixel (x right, y down; pixel (i, j) covers [i, i + 1) × [j, j + 1)) where an
/// LPS point projects in render_overview(vertices, ·, request), for picking and marks on the
/// client side. Only the vertices' positions matter (the fit); faces are not needed. Throws
/// InvalidInputError as render_overview does for the vertices, sizes, directions and `lps`.
Eigen::Vector2d overview_pixel(const Points3f& vertices, const OverviewRequest& request,
                               const Eigen::Vector3d& lps);

}  // namespace colonflat::render
