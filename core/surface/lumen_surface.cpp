// The lumen wall of one segment: iso-surface → largest component → OpenMesh → isotropic remesh
// → verified closed manifold. Of the iso-surface's components only the one enclosing the most
// volume is the wall: the others are gas the field's margin clipped, or tissue floating in the
// lumen.
#include "core/surface/lumen_surface.hpp"

#include <cmath>
#include <string>

#include "core/common/errors.hpp"
#include "core/surface/isosurface.hpp"
#include "core/surface/remesh.hpp"

namespace colonflat {
namespace {

void validate(const SurfaceOptions& o) {
  if (!std::isfinite(o.iso_hu)) throw InvalidInputError("surface: the iso level must be finite");
  if (!(o.target_edge_mm > 0.01 && o.target_edge_mm < 100))
    throw InvalidInputError("surface: target edge length " + std::to_string(o.target_edge_mm) +
                            " mm is outside (0.01, 100) mm");
  if (!(o.max_deviation_mm > 0 && std::isfinite(o.max_deviation_mm)))
    throw InvalidInputError("surface: the maximum deviation must be positive");
}

}  // namespace

SurfaceMesh extract_lumen_surface(const Volume& cleansed, const LabelVolume& lumen, int segment_id,
                                  const SurfaceOptions& options, const ProgressFn& progress) {
  validate(options);
  report_progress(progress, "surface", 0.0);
  const std::string where = "surface: segment " + std::to_string(segment_id);
  const SegmentField field(cleansed, lumen, segment_id);
  if (field.segment_voxels() == 0) throw InvalidInputError(where + " has no voxels");
  SurfaceMesh mesh;
  {
    TriangleSoup soup = extract_isosurface(field, options.iso_hu);
    if (soup.triangles.empty())
      throw TopologyError(where + ": no iso-surface at " + std::to_string(options.iso_hu) +
                          " HU (the segment is not darker than the level)");
    keep_largest_component(soup);
    report_progress(progress, "surface", 0.15);
    mesh = to_surface_mesh(soup);
  }
  report_progress(progress, "surface", 0.25);
  RemeshOptions remesh;
  remesh.target_edge_mm = options.target_edge_mm;
  remesh.max_deviation_mm = options.max_deviation_mm;
  remesh_isotropic(
      mesh, IsoProjector(field, options.iso_hu), remesh,
      [&](std::string_view, double f) { report_progress(progress, "surface", 0.25 + 0.7 * f); });
  mesh.update_normals();
  const ManifoldReport report = check_manifold(mesh);
  if (!report.closed_manifold() || report.components != 1 || report.degenerate_faces != 0)
    throw TopologyError(where + ": the wall is not one closed manifold without degenerate faces: " +
                        report.summary());
  report_progress(progress, "surface", 1.0);
  return mesh;
}

}  // namespace colonflat
