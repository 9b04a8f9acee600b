#pragma once
// Any tube-like lumen surface (from our surface stage or another tool: closed, open at one or both
// ends, with handles, with stray pieces) made into the annulus that the conformal map needs.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/common/progress.hpp"
#include "core/surface/surface_mesh.hpp"
#include "core/topology/handles.hpp"

namespace colonflat {

struct TubeAnnulusOptions {
  /// Overrides the automatic orientation: the end nearer to this point is the rectum end.
  std::optional<Eigen::Vector3d> rectum_hint_lps;
  HandleRemovalOptions handles;
  /// Radius of the disk removed at an end that was closed, as a fraction of the tube's mean
  /// radius (area / (2π · end-to-end geodesic length)).
  double end_opening_fraction = 0.5;
};

struct TubeAnnulus {
  SurfaceMesh::HalfedgeHandle rectum_boundary, cecum_boundary;  ///< one halfedge on each loop
  Eigen::Vector3d rectum_end_lps = Eigen::Vector3d::Zero(), cecum_end_lps = Eigen::Vector3d::Zero();
  int genus_before = 0;
  int boundary_loops_before = 0;
  std::vector<RemovedHandle> handles;
  std::vector<std::string> warnings;  ///< what was repaired: dropped pieces, filled small holes
};

/// Makes `mesh` a connected genus-0 surface with exactly two boundary loops, the tube's ends, and
/// says which is the rectum's. In order:
///  1. only the largest edge-connected piece is kept (a warning names how many were dropped);
///  2. with more than two boundary loops, all but the two longest are filled (holes in the wall);
///  3. if the tube has handles or fewer than two open ends, its open ends are filled, the handles
///     removed (remove_handles), and the ends opened again (open_tube_ends): at the filled loops'
///     centroids, and where an end is closed at the surface point geodesically farthest from the
///     other end (both ends by a double sweep if the tube is closed).
/// An untouched open genus-0 tube keeps its own boundary loops. Rectum end: the lower rectum score
///     score(end) = z_LPS + 0.5 · |x_LPS − x_mid|,  x_mid the mesh's bounding-box centre,
/// the rule the CT centerline uses (inferior, near the midline), unless the hint is given.
/// Preconditions: a manifold triangle mesh (as read_mesh returns). Throws TopologyError if the mesh
/// has no faces, pinched vertices, or cannot be made an annulus within the handle options; and
/// InvalidInputError for non-finite options. Collects garbage: earlier handles become invalid.
TubeAnnulus make_tube_annulus(SurfaceMesh& mesh, const TubeAnnulusOptions& options = {},
                              const ProgressFn& progress = {});

}  // namespace colonflat
