#include "core/study/study_record.hpp"

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/geometry_json.hpp"

namespace colonflat::study_detail {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json handles_json(const std::vector<RemovedHandle>& handles) {
  json out = json::array();
  for (const auto& h : handles)
    out.push_back({{"loop_length_mm", h.loop_length_mm},
                   {"center_lps", point_json(h.center_lps)},
                   {"fill_area_mm2", h.fill_area_mm2}});
  return out;
}

}  // namespace

json study_json(const PrecomputeResult& r, json input) {
  json segments = json::array(), handles = json::array();
  int genus_before = 0, genus_after = 0;
  size_t vertices = 0, faces = 0;
  double length = 0;
  for (const auto& s : r.segments) {
    segments.push_back({{"id", s.id},
                        {"length_mm", s.length_mm},
                        {"volume_mm3", s.volume_mm3},
                        {"flattened", s.flattened},
                        {"genus_before", s.genus_before},
                        {"genus_after", s.genus_after},
                        {"handles", handles_json(s.handles)},
                        {"vertices", s.vertices},
                        {"faces", s.faces},
                        {"annulus", s.flattened ? "annulus-" + std::to_string(s.id) + ".ply" : ""},
                        {"flat", s.flattened ? "flat-" + std::to_string(s.id) + ".ply" : ""}});
    if (s.flattened) segments.back().update(s.flattening);
    for (const auto& h : handles_json(s.handles)) handles.push_back(h);
    genus_before += s.genus_before;
    genus_after += s.genus_after;
    vertices += s.vertices;
    faces += s.faces;
    if (s.flattened) length += s.length_mm;
  }
  json timings = json::object();
  for (const auto& [name, seconds] : r.timings_s) timings[name] = seconds;
  json first = json::object();  // the rectum-side flattened segment's map, for one-map readers
  for (const auto& s : r.segments)
    if (s.flattened && first.empty())
      first = {{"segment_id", s.id},
               {"rectangle", s.flattening["rectangle"]},
               {"distortion", s.flattening["distortion"]}};
  return {{"format", "colonflat-study/1"},
          {"frame", "DICOM patient coordinates (LPS), mm"},
          {"input", std::move(input)},
          {"colon_length_mm", length},
          {"segments", segments},
          {"genus_before", genus_before},
          {"genus_after", genus_after},
          {"handles", handles},
          {"rectangle", first.value("rectangle", json())},
          {"distortion", first.value("distortion", json())},
          {"rectangle_segment_id", first.value("segment_id", 0)},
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

void publish_study(const fs::path& study_dir, const std::function<void(const fs::path&)>& write) {
  std::error_code ec;
  if (!study_dir.parent_path().empty()) fs::create_directories(study_dir.parent_path(), ec);
  const fs::path staging = temporary_sibling(study_dir);
  fs::create_directories(staging, ec);
  if (ec) throw IoError(staging.string() + ": cannot create: " + ec.message());
  try {
    write(staging);
    publish_directory(staging, study_dir);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
}

}  // namespace colonflat::study_detail
