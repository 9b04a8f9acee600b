#pragma once
// Intrinsic Delaunay triangulation (Bobenko & Springborn 2007; Fisher et al. 2007): the same
// polyhedral surface and the same vertices, re-triangulated by edge flips that only change edge
// lengths, until every interior edge has α + β ≤ π, i.e. a non-negative cotangent weight. Its
// Laplacian obeys the maximum principle, which is what keeps the harmonic maps free of flips;
// clamping negative weights instead would change the metric and break conformality.
#include <vector>

#include "core/conformal/halfedge_mesh.hpp"

namespace colonflat::conformal {

struct IntrinsicTriangulation {
  Halfedges he;                ///< connectivity; may hold loops and multi-edges after flips
  std::vector<double> length;  ///< per halfedge (twins equal)

  /// Cotangent of the angle opposite halfedge h in its face.
  [[nodiscard]] double cot_opposite(int h) const;
  /// The cotangent weight ½ (cot α + cot β) of h's edge (½ cot α on the boundary).
  [[nodiscard]] double weight(int h) const;
  [[nodiscard]] double face_area(int f) const;
};

/// The intrinsic triangulation of a mesh as it is (edge lengths from the points).
IntrinsicTriangulation intrinsic_from(const std::vector<Eigen::Vector3d>& points,
                                      const Halfedges& he);

/// Flips interior edges until all are Delaunay; boundary edges never move. Returns the number of
/// flips.
long flip_to_delaunay(IntrinsicTriangulation& tri);

/// Where the apex of a triangle with base length `base` and sides `to_start`, `to_end` lies, in
/// the frame with the base from (0, 0) to (base, 0), apex above.
Eigen::Vector2d layout_apex(double base, double to_start, double to_end);

/// The area of a triangle with side lengths a, b, c (Kahan's cancellation-free Heron formula).
double triangle_area(double a, double b, double c);

}  // namespace colonflat::conformal
