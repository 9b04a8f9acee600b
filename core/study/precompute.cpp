#include "core/study/precompute.hpp"

#include <chrono>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/nifti.hpp"
#include "core/io/volume_io.hpp"
#include "core/study/flat_mesh_file.hpp"
#include "core/study/segment_flattening.hpp"
#include "core/study/study_record.hpp"
#include "core/surface/mesh_io.hpp"

namespace colonflat {
namespace fs = std::filesystem;
using namespace study_detail;

namespace {

StudyCtInput ct_input(const Volume& ct, VolumeFormat format) {
  const StudyMetadata& m = ct.metadata();
  // Patient name and ID stay out: the study directory is served and logged; UIDs link to PACS.
  StudyCtInput in;
  in.format = format;
  in.volume = ct.geometry();
  in.modality = m.modality;
  in.study_description = m.study_description;
  in.series_description = m.series_description;
  in.study_instance_uid = m.study_instance_uid;
  in.series_instance_uid = m.series_instance_uid;
  in.frame_of_reference_uid = m.frame_of_reference_uid;
  in.patient_position = m.patient_position;
  return in;
}

Volume label_volume_as_ct(const LabelVolume& labels) {
  std::vector<int16_t> voxels(labels.labels.begin(), labels.labels.end());
  return Volume(labels.geometry, std::move(voxels));
}

void append_mesh(SurfaceMesh& into, const SurfaceMesh& part) {
  std::vector<SurfaceMesh::VertexHandle> map(part.n_vertices());
  for (auto v : part.vertices()) map[v.idx()] = into.add_vertex(part.point(v));
  for (auto f : part.faces()) {
    std::vector<SurfaceMesh::VertexHandle> corners;
    for (auto v : part.fv_range(f)) corners.push_back(map[v.idx()]);
    into.add_face(corners);
  }
}

// Which lumen segment a centerline runs through: the label at its middle sample.
int segment_of(const Centerline& c, const LabelVolume& lumen) {
  const Eigen::Vector3d ijk = lumen.geometry.lps_to_index(c.point_at(0.5 * c.length_mm()));
  const int64_t i = std::lround(ijk.x()), j = std::lround(ijk.y()), k = std::lround(ijk.z());
  if (!lumen.contains(i, j, k) || lumen.at(i, j, k) == 0)
    throw TopologyError("centerline: the middle of a centerline lies outside the lumen");
  return lumen.at(i, j, k);
}

struct SegmentSurfaces {
  SurfaceMesh closed;
  SurfaceMesh annulus;
  SurfaceMesh::HalfedgeHandle rectum_boundary, cecum_boundary;
};

SegmentSurfaces denoise_and_open(const ColonSegmentation& seg, SegmentResult& s,
                                 const PrecomputeOptions& o, StageClock& clock,
                                 const ProgressFn& progress) {
  SegmentSurfaces out;
  out.closed = clock.run("surface", [&] {
    return extract_lumen_surface(seg.cleansed, seg.lumen, s.id, o.surface, progress);
  });
  s.genus_before = genus(out.closed);
  s.handles =
      clock.run("topology", [&] { return remove_handles(out.closed, o.handles, progress); });
  s.genus_after = genus(out.closed);
  s.vertices = out.closed.n_vertices();
  s.faces = out.closed.n_faces();
  clock.run("open_ends", [&] {
    out.annulus = out.closed;
    const auto& c = s.centerline;
    const double r0 = o.end_opening_fraction * c.radii().front(),
                 r1 = o.end_opening_fraction * c.radii().back();
    std::tie(out.rectum_boundary, out.cecum_boundary) =
        open_tube_ends(out.annulus, c.points().front(), c.points().back(), std::max(r0, r1));
  });
  return out;
}

// The segment's map onto its rectangle, with its cameras on the CT centerline, and what a
// fly-through along that centerline shows of its wall.
FlatMeshFile flatten(const SegmentSurfaces& surfaces, SegmentResult& s, const PrecomputeOptions& o,
                     StageClock& clock, const ProgressFn& progress) {
  const FlattenedSegment flat = clock.run("flatten", [&] {
    return flatten_segment(surfaces.annulus, surfaces.rectum_boundary, surfaces.cecum_boundary,
                           s.centerline, o.conformal, progress);
  });
  s.width_mm = flat.map.width;
  s.height_mm = flat.map.height;
  s.distortion = flat.map.distortion;
  s.map = study_segment_map(flat);
  FlatMeshFile file = flat_mesh_file(flat);
  s.map.flythrough = clock.run("flythrough", [&] {
    return coverage::flythrough_coverage(file.position_lps, file.triangles, file.arclength_mm,
                                         s.centerline, o.flythrough, progress);
  });
  return file;
}

struct SegmentFiles {
  int id = 0;
  SurfaceMesh annulus;
  FlatMeshFile flat;
};

void write_study(const fs::path& dir, const PrecomputeResult& r, const Volume& ct,
                 VolumeFormat format, const ColonSegmentation& seg, const SurfaceMesh& closed,
                 const std::vector<SegmentFiles>& files) {
  write_nifti(seg.cleansed, dir / "cleansed.nii");
  write_nifti(label_volume_as_ct(seg.lumen), dir / "lumen.nii.gz");
  write_ply(closed, dir / "surface.ply");
  for (const auto& f : files) {
    write_ply(f.annulus, dir / ("annulus-" + std::to_string(f.id) + ".ply"));
    write_flat_mesh(f.flat, dir / ("flat-" + std::to_string(f.id) + ".ply"));
  }
  write_file_atomically(dir / "centerline.json", centerlines_json(r).dump() + "\n");
  write_study_document(dir / "study.json", study_document(r, ct_input(ct, format)));
}

}  // namespace

PrecomputeResult run_precompute(const fs::path& input, const fs::path& study_dir,
                                const PrecomputeOptions& o, const ProgressFn& progress) {
  PrecomputeResult result;
  StageClock clock(result);
  const VolumeFormat format = detect_volume_format(input);
  const Volume ct = clock.run("read", [&] { return read_volume(input); });
  result.warnings = ct.warnings;
  const ColonSegmentation seg =
      clock.run("segmentation", [&] { return segment_colon(ct, o.segmentation, progress); });
  result.warnings.insert(result.warnings.end(), seg.warnings.begin(), seg.warnings.end());

  std::vector<int> ids;
  for (const auto& s : seg.segments) {
    if (s.flatten)
      ids.push_back(s.id);
    else
      result.warnings.push_back("segment " + std::to_string(s.id) + " is " +
                                std::to_string(int(s.length_mm)) +
                                " mm long, below the flattening threshold; reported only");
  }
  if (ids.empty())
    throw InvalidInputError(input.string() + ": no colon segment is long enough to flatten");
  const std::vector<Centerline> centerlines = clock.run(
      "centerline", [&] { return extract_centerlines(seg.lumen, ids, o.centerline, progress); });

  SurfaceMesh all_closed;
  std::vector<SegmentFiles> files;
  for (const Centerline& c : centerlines) {
    SegmentResult s;
    s.id = segment_of(c, seg.lumen);
    s.centerline = c;
    s.length_mm = c.length_mm();
    s.flattened = true;
    for (const auto& info : seg.segments)
      if (info.id == s.id) s.volume_mm3 = info.volume_mm3;
    SegmentSurfaces surfaces = denoise_and_open(seg, s, o, clock, progress);
    append_mesh(all_closed, surfaces.closed);
    FlatMeshFile flat = flatten(surfaces, s, o, clock, progress);
    files.push_back({s.id, std::move(surfaces.annulus), std::move(flat)});
    result.segments.push_back(std::move(s));
  }
  for (const auto& info : seg.segments)
    if (!info.flatten)
      result.segments.push_back(
          {info.id, info.length_mm, info.volume_mm3, false, 0, 0, {}, 0, 0, {}, 0, 0, {}, {}});

  clock.run("write", [&] {
    publish_study(study_dir, [&](const fs::path& staging) {
      write_study(staging, result, ct, format, seg, all_closed, files);
    });
  });
  // study.json was written before the write stage's own time was known: record it once more.
  write_study_document(study_dir / "study.json", study_document(result, ct_input(ct, format)));
  return result;
}

}  // namespace colonflat
