#include "server/http/open_studies.hpp"

#include <algorithm>

#include "core/study/study_document.hpp"
#include "server/http/problem.hpp"
#include "server/jobs/background_priority.hpp"
#include "server/store/content_version.hpp"

namespace colonflat::server {
using nlohmann::json;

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
    const json study = to_json(read_study_document(store_.study_dir(id) / "study.json"));
    for (const char* key : {"input", "colon_length_mm", "rectangle", "distortion", "segments",
                            "genus_before", "genus_after", "timings_s", "warnings"})
      if (study.contains(key)) summary[key] = study[key];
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
  // The renderer starts on this thread, so its GPU's worker threads (llvmpipe's) keep the
  // readers' priority; reading the study and preparing its scene (seconds of CPU) run in the
  // background, so that other studies' tiles keep theirs meanwhile.
  s->renderer = std::make_unique<render::Renderer>(options_.renderer);
  run_in_background([&] {
    s->view = std::make_shared<const StudyView>(open_study(store_.study_dir(id)));
    s->renderer->set_scene(s->view->segments.front().scene);
  });
  const auto& mesh = s->view->segments.front().scene->mesh;
  s->full = render::flat_image_size(mesh.width_mm, mesh.height_mm);
  s->version = study_content_version(
      store_.study_dir(id), std::string(render::kRendererVersion) + "\n" + s->renderer->device());
  return s;
}

}  // namespace colonflat::server
