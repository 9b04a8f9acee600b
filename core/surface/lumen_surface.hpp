#pragma once
// The lumen wall as a closed, consistently oriented 2-manifold triangle mesh (LPS mm), extracted
// from the cleansed CT at sub-voxel accuracy and remeshed to a target resolution.
#include <string>
#include <vector>

#include "core/common/progress.hpp"
#include "core/io/label_volume.hpp"
#include "core/io/volume.hpp"
#include "core/surface/surface_mesh.hpp"

namespace colonflat {

struct SurfaceOptions {
  double iso_hu = -500.0;           ///< the air–wall level
  double target_edge_mm = 0.8;      ///< mean edge length after remeshing
  double max_deviation_mm = 0.2;    ///< remeshing may not move the surface further than this
};

/// Extracts the wall of lumen segment `segment_id`: the iso-surface of `cleansed` at
/// options.iso_hu around that segment only (other gas is ignored), normals pointing into the
/// lumen, one closed connected component, no degenerate triangles, remeshed to the target edge
/// length without changing topology. Throws InvalidInputError if the segment is empty, or
/// TopologyError if the result fails the manifold checks.
SurfaceMesh extract_lumen_surface(const Volume& cleansed, const LabelVolume& lumen, int segment_id,
                                  const SurfaceOptions& options = {}, const ProgressFn& progress = {});

struct ManifoldReport {
  size_t vertices = 0, faces = 0, edges = 0;
  size_t boundary_loops = 0;
  size_t components = 0;
  size_t non_manifold_edges = 0;     ///< edges without exactly two faces (or one on a boundary)
  size_t non_manifold_vertices = 0;  ///< vertices whose link is not a single cycle / path
  size_t degenerate_faces = 0;       ///< zero area or an angle below 1e-3 rad (needles)
  bool consistently_oriented = true;
  int euler_characteristic = 0;
  int genus = 0;                     ///< (2 − χ − boundary_loops) / 2 per component sum
  double mean_edge_mm = 0, min_edge_mm = 0, max_edge_mm = 0;
  [[nodiscard]] bool closed_manifold() const {
    return boundary_loops == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0 && consistently_oriented;
  }
  [[nodiscard]] std::string summary() const;
};

/// Verifies the mesh rather than assuming it: counts every violation listed in ManifoldReport.
ManifoldReport check_manifold(const SurfaceMesh& mesh);

}  // namespace colonflat
