#pragma once
// Topological denoising (the paper, section 2): the colon is a tube, so every handle of its
// surface is noise. Each is removed by cutting along its shortest non-separating loop and
// filling both holes; then the tube's ends are opened into an annulus.
#include <Eigen/Core>
#include <vector>

#include "core/common/progress.hpp"
#include "core/surface/surface_mesh.hpp"

namespace colonflat {

/// Genus of a mesh from its Euler characteristic: sum over components of (2 − χ_c − b_c) / 2.
int genus(const SurfaceMesh& mesh);

/// Closes the hole whose boundary contains the boundary halfedge `boundary` with a fair patch:
/// concentric rings spaced like the hole's edges, then umbrella smoothing of the interior with
/// the boundary fixed. The patch is oriented like the surrounding faces. Returns its area.
/// Throws TopologyError if `boundary` is not on a simple boundary loop.
double fill_hole(SurfaceMesh& mesh, SurfaceMesh::HalfedgeHandle boundary);

struct RemovedHandle {
  double loop_length_mm = 0;
  Eigen::Vector3d center_lps = Eigen::Vector3d::Zero();  ///< centroid of the cut loop
  double fill_area_mm2 = 0;                              ///< area of the two patches
};

struct HandleRemovalOptions {
  double max_loop_length_mm = 200.0;  ///< loops longer than this are not cut (would seal the lumen)
  int max_handles = 100;
  /// Arc between the base vertices of the loop search along each generator cycle: the loops
  /// found are within about this much of the shortest (0: every vertex, exact but slower).
  double base_spacing_mm = 1.0;
};

/// Removes every handle of the closed mesh, shortest loop first, until genus 0. Preconditions:
/// closed, manifold, consistently oriented, one component. Throws TopologyError if a handle
/// cannot be removed within the options' limits. Not quadratic: a 1M-triangle surface with 10
/// handles takes seconds. Collects garbage, so earlier handles into the mesh become invalid.
std::vector<RemovedHandle> remove_handles(SurfaceMesh& mesh,
                                          const HandleRemovalOptions& options = {},
                                          const ProgressFn& progress = {});

/// Opens a closed genus-0 tube into an annulus by removing a small geodesic disk around the
/// surface point nearest to each end point (LPS). Afterwards boundary 0 is the loop at
/// `rectum_end_lps` and boundary 1 the loop at `cecum_end_lps`; returns one halfedge on each.
/// Throws TopologyError if the mesh is not a closed genus-0 surface or the disks would meet.
/// Collects garbage (earlier handles become invalid; the two returned are valid afterwards).
std::pair<SurfaceMesh::HalfedgeHandle, SurfaceMesh::HalfedgeHandle> open_tube_ends(
    SurfaceMesh& mesh, const Eigen::Vector3d& rectum_end_lps, const Eigen::Vector3d& cecum_end_lps,
    double disk_radius_mm);

}  // namespace colonflat
