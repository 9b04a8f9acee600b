#include "core/study/study_scene.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/nifti.hpp"
#include "core/study/flat_mesh_file.hpp"

namespace colonflat {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json read_json_file(const fs::path& path) {
  const std::string text = read_file_bytes(path);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw InvalidInputError(path.string() + ": not valid JSON: " + e.what());
  }
}

// Rows at s = 0, 1, 2, … mm (the last at the end if the length is not whole).
render::Points3f camera_path(const Centerline& c) {
  const int rows = int(std::floor(c.length_mm())) + 1;
  render::Points3f path(rows, 3);
  for (int i = 0; i < rows; ++i) path.row(i) = c.point_at(double(i)).cast<float>().transpose();
  return path;
}

Centerline centerline_of(const json& centerlines, int id, const fs::path& dir) {
  for (const auto& c : centerlines.value("segments", json::array()))
    if (c.value("segment_id", -1) == id) return Centerline::from_json(c);
  throw InvalidInputError((dir / "centerline.json").string() + ": no centerline for segment " +
                          std::to_string(id));
}

// flat-<id>.ply and study.json record one rectangle (both written with 17 digits).
void check_rectangle(const FlatMeshFile& flat, const StudySegmentMap& map, const fs::path& ply,
                     const fs::path& study_json) {
  const auto close = [](double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, b); };
  if (!close(flat.width_mm, map.width_mm) || !close(flat.height_mm, map.height_mm))
    throw InvalidInputError(ply.string() + ": rectangle " + std::to_string(flat.width_mm) + " x " +
                            std::to_string(flat.height_mm) + " mm, but " + study_json.string() +
                            " records " + std::to_string(map.width_mm) + " x " +
                            std::to_string(map.height_mm) + " mm");
}

// Every segment's centerline from centerline.json, in study.json's order.
std::vector<Centerline> segment_centerlines(const fs::path& dir, const StudyDocument& document) {
  const json centerlines = read_json_file(dir / "centerline.json");
  std::vector<Centerline> all;
  for (const StudySegmentRecord& s : document.segments)
    all.push_back(centerline_of(centerlines, s.id, dir));
  return all;
}

ColonLayout layout_of(const StudyDocument& document, const std::vector<Centerline>& centerlines) {
  std::vector<int> ids;
  std::vector<bool> flattened;
  for (const StudySegmentRecord& s : document.segments) {
    ids.push_back(s.id);
    flattened.push_back(s.flattened());
  }
  return colon_layout(centerlines, ids, flattened);
}

// The anatomy, or why the geometry allows none: the study opens either way.
ColonAnatomy anatomy_or_undecided(const std::vector<Centerline>& centerlines,
                                  const ColonLayout& layout) {
  try {
    return colon_anatomy(centerlines, layout);
  } catch (const AnatomyUndecidedError& e) {
    ColonAnatomy undecided;
    undecided.undecided = e.what();
    return undecided;
  }
}

// The layout of the segments' centerlines and the anatomy it gives.
StudyColon colon_of(const StudyDocument& document, const std::vector<Centerline>& centerlines) {
  StudyColon colon{layout_of(document, centerlines), {}};
  colon.anatomy = anatomy_or_undecided(centerlines, colon.layout);
  return colon;
}

}  // namespace

StudyColon read_study_colon(const fs::path& dir, const StudyDocument& document) {
  return colon_of(document, segment_centerlines(dir, document));
}

render::FlatMesh render_mesh(const FlatMeshFile& f) {
  render::FlatMesh m;
  const Eigen::Index n = Eigen::Index(f.position_lps.size());
  m.positions.resize(n, 3);
  m.uv.resize(n, 2);
  m.camera_s.resize(n);
  Eigen::VectorXf k(n), log_area(n);
  for (Eigen::Index v = 0; v < n; ++v) {
    m.positions.row(v) = f.position_lps[size_t(v)].transpose();
    m.uv.row(v) = f.uv[size_t(v)].transpose();
    m.camera_s[v] = f.arclength_mm[size_t(v)];
    k[v] = f.qc[size_t(v)];
    log_area[v] = f.log_area[size_t(v)];
  }
  m.faces.resize(Eigen::Index(f.triangles.size()), 3);
  for (size_t t = 0; t < f.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) m.faces(Eigen::Index(t), c) = f.triangles[t][size_t(c)];
  m.width_mm = f.width_mm;
  m.height_mm = f.height_mm;
  m.scalars["K"] = std::move(k);
  m.scalars["log_area"] = std::move(log_area);
  return m;
}

const StudySegmentView& StudyView::segment(int id) const {
  for (const auto& s : segments)
    if (s.id == id) return s;
  throw InvalidInputError(dir.string() + ": no flattened segment " + std::to_string(id));
}

StudyView open_study(const fs::path& dir) {
  StudyView view;
  view.dir = dir;
  view.document = read_study_document(dir / "study.json");
  if (!view.document.first_flattened())
    throw InvalidInputError((dir / "study.json").string() + ": no flattened segment");
  if (!fs::is_regular_file(dir / "cleansed.nii"))
    throw InvalidInputError(dir.string() +
                            ": the study has no CT (cleansed.nii); a study made from a mesh alone "
                            "cannot be ray cast");
  view.ct = std::make_shared<const Volume>(read_nifti(dir / "cleansed.nii"));
  const std::vector<Centerline> all = segment_centerlines(dir, view.document);
  StudyColon colon = colon_of(view.document, all);
  view.layout = std::move(colon.layout);
  view.anatomy = std::move(colon.anatomy);
  for (size_t k = 0; k < view.document.segments.size(); ++k) {
    const StudySegmentRecord& s = view.document.segments[k];
    if (!s.flattened()) continue;
    StudySegmentView seg;
    seg.id = s.id;
    seg.centerline = all[k];
    const FlatMeshFile flat = read_flat_mesh(dir / s.flat_file);
    check_rectangle(flat, *s.map, dir / s.flat_file, dir / "study.json");
    auto scene = std::make_shared<render::RenderScene>();
    scene->ct = view.ct;
    scene->mesh = render_mesh(flat);
    scene->camera_path = camera_path(seg.centerline);
    seg.locator = std::make_shared<const render::WallLocator>(scene);  // validates the scene
    seg.scene = std::move(scene);
    view.segments.push_back(std::move(seg));
  }
  return view;
}

StudyWall read_study_wall(const fs::path& dir) {
  StudyWall wall;
  wall.document = read_study_document(dir / "study.json");
  if (!wall.document.first_flattened())
    throw InvalidInputError((dir / "study.json").string() + ": no flattened segment");
  const std::vector<Centerline> all = segment_centerlines(dir, wall.document);
  wall.colon = colon_of(wall.document, all);
  for (size_t k = 0; k < wall.document.segments.size(); ++k) {
    const StudySegmentRecord& s = wall.document.segments[k];
    if (!s.flattened()) continue;
    FlatMeshFile flat = read_flat_mesh(dir / s.flat_file);
    check_rectangle(flat, *s.map, dir / s.flat_file, dir / "study.json");
    wall.segments.push_back({s.id, all[k], std::move(flat)});
  }
  return wall;
}

}  // namespace colonflat
