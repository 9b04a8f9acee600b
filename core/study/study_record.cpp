#include "core/study/study_record.hpp"

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"

namespace colonflat::study_detail {
namespace fs = std::filesystem;
using nlohmann::json;

StudyDocument study_document(const PrecomputeResult& r, StudyInput input) {
  StudyDocument doc;
  doc.input = std::move(input);
  for (const auto& s : r.segments) {
    StudySegmentRecord& out = doc.segments.emplace_back();
    out.id = s.id;
    out.length_mm = s.length_mm;
    out.volume_mm3 = s.volume_mm3;
    out.genus_before = s.genus_before;
    out.genus_after = s.genus_after;
    out.handles = s.handles;
    out.vertices = s.vertices;
    out.faces = s.faces;
    if (!s.flattened) continue;
    out.annulus_file = "annulus-" + std::to_string(s.id) + ".ply";
    out.flat_file = "flat-" + std::to_string(s.id) + ".ply";
    out.map = s.map;
  }
  for (const auto& [name, seconds] : r.timings_s) doc.timings_s[name] = seconds;
  doc.warnings = r.warnings;
  return doc;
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
