#pragma once
// Isotropic remeshing of a closed triangle mesh that lies on an implicit surface (Botsch and
// Kobbelt 2004): split long edges, collapse short ones, flip towards valence 6, smooth
// tangentially and project back onto the surface. Every operation is topology-preserving (the
// collapse checks the link condition) and is refused if it would fold a face, create a needle
// or move the mesh further from the surface than the allowed deviation; where the input already
// breaks a limit (the extraction's slivers, a fold thinner than a voxel) an operation may not
// make it worse. A final repair removes what is left below the needle angle.
#include <Eigen/Core>
#include <cstddef>
#include <optional>

#include "core/common/progress.hpp"
#include "core/surface/surface_mesh.hpp"

namespace colonflat {

/// The surface the mesh approximates. Implementations must be thread-safe.
class SurfaceOracle {
 public:
  virtual ~SurfaceOracle() = default;
  /// A point of the surface near `p`, or nullopt if none is found within `max_move_mm`.
  [[nodiscard]] virtual std::optional<Eigen::Vector3d> project(const Eigen::Vector3d& p,
                                                               double max_move_mm) const = 0;
  /// The first point of the surface on the line p + s·direction, |s| ≤ max_move_mm (nearest
  /// first), or nullopt. Robust where project() is not: near a ridge of the field, where its
  /// gradient vanishes (inside a thin strand or fold).
  [[nodiscard]] virtual std::optional<Eigen::Vector3d> project_along(
      const Eigen::Vector3d& p, const Eigen::Vector3d& direction, double max_move_mm) const = 0;
  /// An estimate of the distance from `p` to the surface (may overestimate far from it).
  [[nodiscard]] virtual double distance(const Eigen::Vector3d& p) const = 0;
};

struct RemeshOptions {
  double target_edge_mm = 0.8;    ///< the mean edge length of the result
  double max_deviation_mm = 0.2;  ///< of vertices, new edges' midpoints and face centroids
  int iterations = 4;             ///< split–collapse–flip–smooth rounds
  double min_angle_deg = 15.0;    ///< no operation may create a smaller angle than this ...
  double needle_angle_deg = 5.0;  ///< ... and the final repair removes every one below this
};

struct RemeshStats {
  size_t splits = 0, collapses = 0, flips = 0, repairs = 0;
  size_t faces_before = 0, faces_after = 0;
  size_t needles_left = 0;              ///< faces with an angle below needle_angle_deg at the end
  double min_angle_deg = 0;             ///< the smallest angle of the result
  double below_min_angle_fraction = 0;  ///< faces with an angle below min_angle_deg
  double max_vertex_deviation_mm = 0;   ///< oracle distance of the worst vertex
  double seconds = 0;
  /// Where the time went: split, collapse, flip, relax (smoothing + projection), repair.
  double split_s = 0, collapse_s = 0, flip_s = 0, relax_s = 0, repair_s = 0;
};

/// Remeshes `mesh` in place (garbage-collected afterwards). Preconditions: closed, manifold,
/// consistently oriented triangles on the oracle's surface (degenerate triangles are fine: they
/// are what the repair is for).
RemeshStats remesh_isotropic(SurfaceMesh& mesh, const SurfaceOracle& oracle,
                             const RemeshOptions& options = {}, const ProgressFn& progress = {});

/// The triangle's smallest interior angle in degrees (0 for a degenerate one).
double min_angle_deg(const SurfaceMesh& mesh, SurfaceMesh::FaceHandle face);

}  // namespace colonflat
