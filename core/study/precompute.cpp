#include "core/study/precompute.hpp"

#include <chrono>
#include <nlohmann/json.hpp>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/geometry_json.hpp"
#include "core/io/nifti.hpp"
#include "core/io/volume_io.hpp"
#include "core/surface/mesh_io.hpp"

namespace colonflat {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Times each stage and records it under its name, in order.
class StageClock {
 public:
  explicit StageClock(PrecomputeResult& result) : result_(result) {}
  template <typename F>
  auto run(const std::string& stage, F&& work) {
    const auto start = std::chrono::steady_clock::now();
    auto record = [&] {
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      for (auto& [name, total] : result_.timings_s)
        if (name == stage) return void(total += s);
      result_.timings_s.emplace_back(stage, s);
    };
    if constexpr (std::is_void_v<decltype(work())>) {
      work();
      record();
    } else {
      auto value = work();
      record();
      return value;
    }
  }

 private:
  PrecomputeResult& result_;
};

json handles_json(const std::vector<RemovedHandle>& handles) {
  json out = json::array();
  for (const auto& h : handles)
    out.push_back({{"loop_length_mm", h.loop_length_mm},
                   {"center_lps", point_json(h.center_lps)},
                   {"fill_area_mm2", h.fill_area_mm2}});
  return out;
}

json study_json(const PrecomputeResult& r, const Volume& ct, VolumeFormat format) {
  json segments = json::array(), handles = json::array();
  int genus_before = 0, genus_after = 0;
  size_t vertices = 0, faces = 0;
  double length = 0;
  for (const auto& s : r.segments) {
    segments.push_back(
        {{"id", s.id},
         {"length_mm", s.length_mm},
         {"volume_mm3", s.volume_mm3},
         {"flattened", s.flattened},
         {"genus_before", s.genus_before},
         {"genus_after", s.genus_after},
         {"handles", handles_json(s.handles)},
         {"vertices", s.vertices},
         {"faces", s.faces},
         {"annulus", s.flattened ? "annulus-" + std::to_string(s.id) + ".ply" : ""}});
    for (const auto& h : handles_json(s.handles)) handles.push_back(h);
    genus_before += s.genus_before;
    genus_after += s.genus_after;
    vertices += s.vertices;
    faces += s.faces;
    if (s.flattened) length += s.length_mm;
  }
  json timings = json::object();
  for (const auto& [name, seconds] : r.timings_s) timings[name] = seconds;
  const StudyMetadata& m = ct.metadata();
  // Patient name and ID stay out: the study directory is served and logged; UIDs link to PACS.
  return {{"format", "colonflat-study/1"},
          {"frame", "DICOM patient coordinates (LPS), mm"},
          {"input",
           {{"format", to_string(format)},
            {"volume", geometry_json(ct.geometry())},
            {"modality", m.modality},
            {"study_instance_uid", m.study_instance_uid},
            {"series_instance_uid", m.series_instance_uid},
            {"frame_of_reference_uid", m.frame_of_reference_uid}}},
          {"colon_length_mm", length},
          {"segments", segments},
          {"genus_before", genus_before},
          {"genus_after", genus_after},
          {"handles", handles},
          {"vertices", vertices},
          {"faces", faces},
          {"timings_s", timings},
          {"warnings", r.warnings}};
}

json centerlines_json(const PrecomputeResult& r) {
  json segments = json::array();
  double total = 0;
  for (const auto& s : r.segments) {
    if (!s.flattened) continue;
    json c = s.centerline.to_json();
    c["segment_id"] = s.id;
    segments.push_back(c);
    total += s.length_mm;
  }
  return {{"format", "colonflat-centerline/1"},
          {"frame", "LPS mm"},
          {"total_length_mm", total},
          {"segments", segments}};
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
    open_tube_ends(out.annulus, c.points().front(), c.points().back(), std::max(r0, r1));
  });
  return out;
}

void write_study(const fs::path& dir, const PrecomputeResult& r, const Volume& ct,
                 VolumeFormat format, const ColonSegmentation& seg, const SurfaceMesh& closed,
                 const std::vector<std::pair<int, SurfaceMesh>>& annuli) {
  write_nifti(seg.cleansed, dir / "cleansed.nii");
  write_nifti(label_volume_as_ct(seg.lumen), dir / "lumen.nii.gz");
  write_ply(closed, dir / "surface.ply");
  for (const auto& [id, mesh] : annuli)
    write_ply(mesh, dir / ("annulus-" + std::to_string(id) + ".ply"));
  write_file_atomically(dir / "centerline.json", centerlines_json(r).dump() + "\n");
  write_file_atomically(dir / "study.json", study_json(r, ct, format).dump(2) + "\n");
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
  std::vector<std::pair<int, SurfaceMesh>> annuli;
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
    annuli.emplace_back(s.id, std::move(surfaces.annulus));
    result.segments.push_back(std::move(s));
  }
  for (const auto& info : seg.segments)
    if (!info.flatten)
      result.segments.push_back(
          {info.id, info.length_mm, info.volume_mm3, false, 0, 0, {}, 0, 0, {}});

  clock.run("write", [&] {
    std::error_code ec;
    if (!study_dir.parent_path().empty()) fs::create_directories(study_dir.parent_path(), ec);
    const fs::path staging = temporary_sibling(study_dir);
    fs::create_directories(staging, ec);
    if (ec) throw IoError(staging.string() + ": cannot create: " + ec.message());
    try {
      write_study(staging, result, ct, format, seg, all_closed, annuli);
      publish_directory(staging, study_dir);
    } catch (...) {
      fs::remove_all(staging, ec);
      throw;
    }
  });
  // study.json was written before the write stage's own time was known: record it once more.
  write_file_atomically(study_dir / "study.json", study_json(result, ct, format).dump(2) + "\n");
  return result;
}

}  // namespace colonflat
