#include "core/study/flatten_mesh.hpp"

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/study/flat_mesh_file.hpp"
#include "core/study/segment_flattening.hpp"
#include "core/study/study_record.hpp"
#include "core/surface/mesh_io.hpp"

namespace colonflat {
namespace fs = std::filesystem;
using namespace study_detail;

PrecomputeResult run_flatten_mesh(const fs::path& mesh_path, const fs::path& study_dir,
                                  const FlattenMeshOptions& o, const ProgressFn& progress) {
  PrecomputeResult result;
  StageClock clock(result);
  report_progress(progress, "reading the mesh", 0.0);
  SurfaceMesh mesh = clock.run("read", [&] { return read_mesh(mesh_path); });
  const StudyMeshInput input{mesh_path.filename().string(), mesh.n_vertices(), mesh.n_faces()};
  const TubeAnnulus tube =
      clock.run("topology", [&] { return make_tube_annulus(mesh, o.annulus, progress); });
  result.warnings = tube.warnings;
  SegmentResult s;
  s.id = 1;
  s.flattened = true;
  s.genus_before = tube.genus_before;
  s.genus_after = 0;
  s.handles = tube.handles;
  s.vertices = mesh.n_vertices();
  s.faces = mesh.n_faces();
  const FlattenedSegment flat = clock.run("flatten", [&] {
    return flatten_segment(mesh, tube.rectum_boundary, tube.cecum_boundary, std::nullopt,
                           o.conformal, progress);
  });
  s.centerline = flat.centerline;
  s.length_mm = flat.centerline.length_mm();
  s.width_mm = flat.map.width;
  s.height_mm = flat.map.height;
  s.distortion = flat.map.distortion;
  s.map = study_segment_map(flat);
  const FlatMeshFile file = flat_mesh_file(flat);
  s.map.flythrough = clock.run("flythrough", [&] {
    return coverage::flythrough_coverage(file.position_lps, file.triangles, file.arclength_mm,
                                         s.centerline, o.flythrough, progress);
  });
  result.segments.push_back(std::move(s));
  clock.run("write", [&] {
    publish_study(study_dir, [&](const fs::path& staging) {
      write_ply(mesh, staging / "annulus-1.ply");
      write_flat_mesh(file, staging / "flat-1.ply");
      write_file_atomically(staging / "centerline.json", centerlines_json(result).dump() + "\n");
      write_study_document(staging / "study.json", study_document(result, input));
    });
  });
  // study.json was written before the write stage's own time was known: record it once more.
  write_study_document(study_dir / "study.json", study_document(result, input));
  return result;
}

}  // namespace colonflat
