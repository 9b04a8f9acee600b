#pragma once
// What a reader needs to measure on the flattened image: along the colon, where each distance
// from the rectum lies (distance marks), and the local scale of the map, which a conformal map
// lets vary (a narrow segment is magnified, a wide one shrunk) — the scale bar follows it.
#include <vector>

#include "core/render/render_scene.hpp"

namespace colonflat {

/// One band of the flat rectangle, v ∈ [v0, v1) (mm of the rectangle).
struct RulerBand {
  double v0_mm = 0, v1_mm = 0;
  /// Centerline arc length (mm from the rectum end) at the band: the mean camera position of its
  /// faces, made non-decreasing along v so that a mark's place is one v.
  double arclength_mm = 0;
  /// Wall mm per rectangle mm: sqrt(3D area / 2D area) of the band's faces. Conformal maps are
  /// locally a similarity, so one number per place is the whole local scale.
  double wall_mm_per_flat_mm = 1;
};

/// The mesh's rectangle [0, W] × [0, H] cut into `bands` equal bands along v. A face belongs to
/// the band of its centroid; a band no face reaches takes its neighbours' values (interpolated).
/// Shapes: mesh.positions #V × 3, mesh.uv #V × 2, mesh.camera_s #V, mesh.faces #F × 3.
/// Returns `bands` bands in v order. Throws InvalidInputError if bands is outside [1, 100000], the
/// mesh has no faces with area in both 3D and 2D, or its arrays disagree.
std::vector<RulerBand> flat_ruler(const render::FlatMesh& mesh, int bands);

}  // namespace colonflat
