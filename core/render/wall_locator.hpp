#pragma once
// The link between the flattened image and the body: a point of the rectangle (u, v) to the wall
// point, its normal, its camera; and back, any LPS point to the nearest wall point and its (u, v).
// What a viewer needs to open the 3D endoluminal view or the MPR at a clicked pixel, and to show
// a point found elsewhere (a PACS annotation, a CAD mark) in the flattened image.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "core/render/render_scene.hpp"

namespace colonflat::render {

struct WallPoint {
  Eigen::Vector2d uv{0, 0};               ///< mm on the rectangle
  Eigen::Vector3d position_lps{0, 0, 0};  ///< on the flat mesh (the wall), LPS mm
  Eigen::Vector3d normal_lps{0, 0, 1};    ///< unit, the mesh face's normal, into the lumen
  double camera_s_mm = 0;                 ///< the interpolated camera parameter (arc length)
  Eigen::Vector3d camera_lps{0, 0, 0};    ///< c(s) on the camera path
  int face = -1;                          ///< the flat mesh face it lies in
  double distance_mm = 0;                 ///< from the query point (nearest() only)
};

/// Spatial indices over the scene's flat mesh, built once (a few hundred ms for 1M faces): a uv
/// grid for point location, a 3D grid for nearest-point queries. Thread-safe for queries.
class WallLocator {
 public:
  /// Throws InvalidInputError if the scene is inconsistent (validate_scene).
  explicit WallLocator(std::shared_ptr<const RenderScene> scene);
  ~WallLocator();
  WallLocator(WallLocator&&) noexcept;
  WallLocator& operator=(WallLocator&&) noexcept;

  /// The wall point shown at (u, v) of the flattened image: barycentric interpolation in the face
  /// containing (flat_wrap_u(u, W), v). u may lie in the overlap band [−b, W + b] (b =
  /// flat_band_mm(W)), where the image repeats the wall across the cut: a band point and its twin
  /// u ± W give the same wall point, whose uv is the canonical one, in [0, W]. nullopt where no
  /// face covers the point (finger tips collapse to nothing, slivers at the rectangle's edge).
  /// Throws InvalidInputError if (u, v) is not finite or outside [−b, W + b] × [0, H].
  [[nodiscard]] std::optional<WallPoint> at_uv(double u, double v) const;

  /// The wall point nearest to `lps` (exact closest point on the mesh's triangles) with its
  /// canonical (u, v), u ∈ [0, W] (render::flat_twin_u gives its copy in the band, if any). Throws
  /// InvalidInputError for a non-finite point.
  [[nodiscard]] WallPoint nearest(const Eigen::Vector3d& lps) const;

  [[nodiscard]] const RenderScene& scene() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// c(s): the camera path at arc length s (mm), linear between its 1 mm rows, clamped.
Eigen::Vector3d camera_at(const RenderScene& scene, double s_mm);

}  // namespace colonflat::render
