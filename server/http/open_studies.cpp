#include "server/http/open_studies.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/errors.hpp"

#include "core/study/study_document.hpp"
#include "server/http/problem.hpp"
#include "server/jobs/background_priority.hpp"
#include "server/store/content_version.hpp"

namespace colonflat::server {
using nlohmann::json;

namespace {

// The whole colon as the API shows it: each segment's place along it (and its IIIF image when
// flattened), and each gap with its length — what no image shows, said so.
json layout_json(const std::string& id, const ColonLayout& layout) {
  json segments = json::array(), gaps = json::array();
  for (const ColonSpan& s : layout.segments) {
    json j = {{"id", s.id},
              {"flattened", s.flattened},
              {"start_mm", s.start_mm},
              {"end_mm", s.end_mm},
              {"length_mm", s.end_mm - s.start_mm}};
    j["iiif"] = s.flattened ? json("/iiif/3/" + id + "-" + std::to_string(s.id) + "/info.json")
                            : json(nullptr);
    segments.push_back(j);
  }
  for (const ColonGap& g : layout.gaps)
    gaps.push_back({{"after_segment", g.after_id},
                    {"before_segment", g.before_id},
                    {"start_mm", g.start_mm},
                    {"end_mm", g.end_mm},
                    {"length_mm", g.length_mm()},
                    {"note", "collapsed: " + std::to_string(std::lround(g.length_mm())) +
                                 " mm not visible — review in 2D"}});
  return {{"segments", segments},
          {"gaps", gaps},
          {"length_mm", layout.length_mm},
          {"flattened_mm", layout.flattened_mm}};
}

// Concatenates the segments' flat meshes' wall positions and faces into colon_positions/faces.
void join_segment_meshes(OpenStudy& s) {
  Eigen::Index vertices = 0, faces = 0;
  for (const OpenSegment& segment : s.segments) {
    vertices += segment.view->scene->mesh.positions.rows();
    faces += segment.view->scene->mesh.faces.rows();
  }
  s.colon_positions.resize(vertices, 3);
  s.colon_faces.resize(faces, 3);
  Eigen::Index v = 0, f = 0;
  for (const OpenSegment& segment : s.segments) {
    const render::FlatMesh& m = segment.view->scene->mesh;
    s.colon_positions.middleRows(v, m.positions.rows()) = m.positions;
    s.colon_faces.middleRows(f, m.faces.rows()) = m.faces.array() + int(v);
    v += m.positions.rows();
    f += m.faces.rows();
  }
}

}  // namespace

const OpenSegment& OpenStudy::segment(int id) const {
  for (const OpenSegment& s : segments)
    if (s.view->id == id) return s;
  std::string ids;
  for (const OpenSegment& s : segments)
    ids += (ids.empty() ? "" : ", ") + std::to_string(s.view->id);
  throw NotFound("the study has no flattened segment " + std::to_string(id) +
                 " (its segments: " + ids + ")");
}

const OpenSegment& OpenStudy::segment_named(const std::string& text) const {
  if (text.empty()) return segments.front();
  if (text.size() > 4 || text.find_first_not_of("0123456789") != std::string::npos)
    throw InvalidInputError("segment must be a segment id (a small number), not '" + text + "'");
  return segment(std::stoi(text));
}

OpenStudies::OpenStudies(const StudyStore& store, Options options)
    : store_(store), options_(std::move(options)) {
  options_.max_open = std::max(1, options_.max_open);
}

std::shared_ptr<OpenStudy> OpenStudies::get(const std::string& id) {
  std::promise<std::shared_ptr<OpenStudy>> promise;
  std::shared_future<std::shared_ptr<OpenStudy>> pending;  // another request's load
  uint64_t ticket = 0;                                     // this request's load
  {  // the hot path of every tile: no database query once the study is open
    std::lock_guard lock(mutex_);
    if (auto it = open_.find(id); it != open_.end()) {
      it->second->last_used = ++clock_;
      return it->second;
    }
    if (auto it = loading_.find(id); it != loading_.end())
      pending = it->second.study;
    else
      loading_.emplace(id, Loading{promise.get_future().share(), ticket = ++tickets_});
  }
  if (pending.valid()) {
    if (options_.hook) options_.hook("waiting", id);
    return pending.get();  // its study, or its error
  }
  try {
    std::shared_ptr<OpenStudy> s = load(id);
    if (options_.hook) options_.hook("loaded", id);
    std::shared_ptr<OpenStudy> evicted;  // freed after the lock: freeing a study takes time
    {
      std::lock_guard lock(mutex_);
      if (still_loading(id, ticket)) {
        evicted = make_room();
        s->last_used = ++clock_;
        open_[id] = s;
        loading_.erase(id);
      }
    }
    promise.set_value(s);
    return s;
  } catch (...) {
    {
      std::lock_guard lock(mutex_);
      if (still_loading(id, ticket)) loading_.erase(id);
    }
    promise.set_exception(std::current_exception());
    throw;
  }
}

std::shared_ptr<OpenStudy> OpenStudies::get_at(const std::string& id, const std::string& version) {
  auto s = get(id);
  if (!version.empty() && version != s->version)
    throw NotFound("version " + version + " of study '" + id + "' is gone (now " + s->version +
                   "): it was flattened again or the renderer changed; fetch info.json again");
  return s;
}

void OpenStudies::forget(const std::string& id) {
  std::shared_ptr<OpenStudy> closing;  // freed after the lock
  std::lock_guard lock(mutex_);
  if (auto it = open_.find(id); it != open_.end()) {
    closing = std::move(it->second);
    open_.erase(it);
  }
  summaries_.erase(id);
  loading_.erase(id);
}

json OpenStudies::summary(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = summaries_.find(id); it != summaries_.end()) return it->second;
  }
  json summary = json::object();
  try {  // read outside the lock: file I/O
    const StudyDocument document = read_study_document(store_.study_dir(id) / "study.json");
    const json study = to_json(document);
    for (const char* key : {"input", "colon_length_mm", "rectangle", "distortion", "segments",
                            "genus_before", "genus_after", "flythrough", "timings_s", "warnings"})
      if (study.contains(key)) summary[key] = study[key];
    // Which scan of its exam the series is: DICOM PatientPosition and the posture it names.
    const StudyCtInput* ct = document.ct_input();
    summary["position"] = ct ? ct->patient_position : std::string();
    summary["position_name"] = patient_position_name(summary["position"]);
    const StudyColon colon = read_study_colon(store_.study_dir(id), document);
    summary["layout"] = layout_json(id, colon.layout);
    summary["coverage"] = colon.layout.coverage();
    summary["anatomy"] = to_json(colon.anatomy.regions);
    summary["anatomy_undecided"] = undecided_json(colon.anatomy);
  } catch (const std::exception&) {
    // Not kept: it may heal. The reason names server paths, so it stays out of the API.
    return {{"error", "study.json unreadable"}};
  }
  std::lock_guard lock(mutex_);
  summaries_.emplace(id, summary);  // a concurrent reader may have put the same one first
  return summary;
}

size_t OpenStudies::count() const {
  std::lock_guard lock(mutex_);
  return open_.size();
}

bool OpenStudies::still_loading(const std::string& id, uint64_t ticket) const {
  const auto it = loading_.find(id);
  return it != loading_.end() && it->second.ticket == ticket;
}

std::shared_ptr<OpenStudy> OpenStudies::make_room() {
  if (open_.size() < size_t(options_.max_open)) return nullptr;
  auto oldest = std::min_element(open_.begin(), open_.end(), [](const auto& a, const auto& b) {
    return a.second->last_used < b.second->last_used;
  });
  std::shared_ptr<OpenStudy> evicted = std::move(oldest->second);
  open_.erase(oldest);
  ++closed_total_;
  return evicted;
}

std::shared_ptr<OpenStudy> OpenStudies::load(const std::string& id) {
  const auto record = store_.get(id);
  if (!record) throw NotFound("no study '" + id + "'");
  if (record->status != StudyStatus::kReady)
    throw Conflict("study '" + id + "' is " + to_string(record->status) + ", not ready");
  ++opened_total_;
  auto s = std::make_shared<OpenStudy>();
  // Reading the study and preparing its scenes (seconds of CPU) run in the background, so that
  // other studies' tiles keep their priority meanwhile; each renderer starts on this thread, so
  // its GPU's worker threads (llvmpipe's) keep the readers' priority.
  run_in_background(
      [&] { s->view = std::make_shared<const StudyView>(open_study(store_.study_dir(id))); });
  for (const StudySegmentView& view : s->view->segments) {
    OpenSegment segment;
    segment.view = &view;
    segment.renderer = std::make_unique<render::Renderer>(options_.renderer);
    run_in_background([&] { segment.renderer->set_scene(view.scene); });
    segment.full = render::flat_image_size(view.scene->mesh.width_mm, view.scene->mesh.height_mm);
    s->segments.push_back(std::move(segment));
  }
  join_segment_meshes(*s);
  s->version =
      study_content_version(store_.study_dir(id), std::string(render::kRendererVersion) + "\n" +
                                                      s->segments.front().renderer->device());
  return s;
}

}  // namespace colonflat::server
