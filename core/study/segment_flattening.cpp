#include "core/study/segment_flattening.hpp"

#include "core/camera/level_set_centerline.hpp"
#include "core/common/errors.hpp"

namespace colonflat {

namespace {

// v = φ·H and u = ψ·H: another height scales the whole map, its angles untouched.
void scale_map(FlatMap& map, double factor) {
  for (auto& p : map.uv) p *= factor;
  map.width *= factor;
  map.height *= factor;
}

}  // namespace

FlattenedSegment flatten_segment(const SurfaceMesh& annulus, SurfaceMesh::HalfedgeHandle rectum,
                                 SurfaceMesh::HalfedgeHandle cecum,
                                 const std::optional<Centerline>& centerline,
                                 const ConformalOptions& options, const ProgressFn& progress) {
  if (centerline && centerline->size() < 2)
    throw InvalidInputError("flatten: the centerline has fewer than two samples");
  ConformalOptions o = options;
  o.height_mm = centerline ? centerline->length_mm() : 1.0;
  FlattenedSegment out;
  out.map = conformal_flatten(annulus, rectum, cecum, o, progress);
  if (centerline) {
    out.centerline = *centerline;
  } else {
    report_progress(progress, "centerline from the map's level sets", 0.95);
    out.centerline = centerline_from_flat_map(out.map);
    scale_map(out.map, out.centerline.length_mm());
  }
  report_progress(progress, "camera registration", 0.97);
  out.cameras = register_cameras(out.map, out.centerline);
  return out;
}

FlatMeshFile flat_mesh_file(const FlattenedSegment& s) {
  FlatMeshFile f;
  f.width_mm = s.map.width;
  f.height_mm = s.map.height;
  const SurfaceMesh& mesh = s.map.mesh;
  f.position_lps.reserve(mesh.n_vertices());
  for (auto v : mesh.vertices())
    f.position_lps.push_back(Eigen::Vector3d(mesh.point(v).data()).cast<float>());
  f.uv.reserve(s.map.uv.size());
  for (const auto& p : s.map.uv) f.uv.push_back(p.cast<float>());
  f.arclength_mm = s.cameras.arclength_mm;
  f.qc = s.map.local.qc;
  f.log_area = s.map.local.log_area;
  f.triangles.reserve(mesh.n_faces());
  for (auto face : mesh.faces()) {
    std::array<int32_t, 3> t{};
    int k = 0;
    for (auto v : mesh.fv_range(face)) t[size_t(k++)] = v.idx();
    f.triangles.push_back(t);
  }
  return f;
}

StudySegmentMap study_segment_map(const FlattenedSegment& s) {
  StudySegmentMap m;
  m.width_mm = s.map.width;
  m.height_mm = s.map.height;
  m.distortion = s.map.distortion;
  m.conformal = s.map.stats;
  m.flat_vertices = s.map.mesh.n_vertices();
  m.flat_faces = s.map.mesh.n_faces();
  for (const auto& [step, seconds] : s.map.timings_s) m.timings_s[step] = seconds;
  return m;
}

}  // namespace colonflat
