#include "server/jobs/export_jobs.hpp"

#include <algorithm>

#include "server/store/study_store.hpp"

namespace colonflat::server {

std::string to_string(ExportStatus status) {
  switch (status) {
    case ExportStatus::kQueued:
      return "queued";
    case ExportStatus::kRunning:
      return "running";
    case ExportStatus::kDone:
      return "done";
    case ExportStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

ExportJobs::ExportJobs(int workers, Work work, Describe describe, size_t kept)
    : work_(std::move(work)), describe_(std::move(describe)), kept_(std::max<size_t>(1, kept)) {
  for (int n = 0; n < std::max(1, workers); ++n) workers_.emplace_back([this] { this->work(); });
}

ExportJobs::~ExportJobs() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (const std::string& id : queue_)
      transition(id, ExportStatus::kQueued, ExportStatus::kFailed, [&](ExportRecord& r) {
        r.error = describe_(std::make_exception_ptr(ExportStopped()));
      });
    queue_.clear();
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

ExportRecord ExportJobs::submit(const std::string& study_id, const std::string& server) {
  ExportRecord r;
  r.id = random_id();
  r.study_id = study_id;
  r.server = server;
  r.created_ms = r.updated_ms = now_ms();
  {
    std::lock_guard lock(mutex_);
    records_[r.id] = r;
    queue_.push_back(r.id);
    changed();
  }
  wake_.notify_one();
  return r;
}

std::optional<ExportRecord> ExportJobs::get(const std::string& study_id,
                                            const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = records_.find(id);
  if (it == records_.end() || it->second.study_id != study_id) return std::nullopt;
  return it->second;
}

std::vector<ExportRecord> ExportJobs::list(const std::string& study_id) const {
  std::vector<ExportRecord> out;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, r] : records_)
      if (r.study_id == study_id) out.push_back(r);
  }
  std::sort(out.begin(), out.end(), [](const ExportRecord& a, const ExportRecord& b) {
    return a.created_ms != b.created_ms ? a.created_ms > b.created_ms : a.id > b.id;
  });
  return out;
}

uint64_t ExportJobs::version() const {
  std::lock_guard lock(mutex_);
  return version_;
}

uint64_t ExportJobs::wait_for_change(uint64_t since, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  change_.wait_for(lock, timeout, [&] { return version_ > since || stopping_; });
  return version_;
}

void ExportJobs::work() {
  for (;;) {
    std::string id;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      id = queue_.front();
      queue_.pop_front();
    }
    run(id);
  }
}

void ExportJobs::run(const std::string& id) {
  ExportRecord job;
  {
    std::lock_guard lock(mutex_);
    if (!transition(id, ExportStatus::kQueued, ExportStatus::kRunning, [](ExportRecord&) {}))
      return;
    job = records_.at(id);
  }
  const ProgressFn progress = [&](std::string_view stage, double fraction) {
    std::lock_guard lock(mutex_);
    if (stopping_) throw ExportStopped();
    ExportRecord& r = records_.at(id);
    r.stage = std::string(stage);
    r.progress = std::clamp(fraction, 0.0, 1.0);
    r.updated_ms = now_ms();
    changed();
  };
  nlohmann::json result;
  std::exception_ptr error;
  try {
    result = work_(job, progress);
  } catch (...) {
    error = std::current_exception();
  }
  // Describe the failure before taking the lock: describe_ may log.
  const nlohmann::json problem = error ? describe_(error) : nlohmann::json();
  std::lock_guard lock(mutex_);
  if (error)
    transition(id, ExportStatus::kRunning, ExportStatus::kFailed,
               [&](ExportRecord& r) { r.error = problem; });
  else
    transition(id, ExportStatus::kRunning, ExportStatus::kDone, [&](ExportRecord& r) {
      r.result = std::move(result);
      r.progress = 1;
    });
}

bool ExportJobs::transition(const std::string& id, ExportStatus from, ExportStatus to,
                            const std::function<void(ExportRecord&)>& update) {
  const auto it = records_.find(id);
  if (it == records_.end() || it->second.status != from) return false;
  it->second.status = to;
  it->second.updated_ms = now_ms();
  update(it->second);
  if (to == ExportStatus::kDone || to == ExportStatus::kFailed) {
    finished_.push_back(id);
    forget_old();
  }
  changed();
  return true;
}

void ExportJobs::forget_old() {
  while (finished_.size() > kept_) {
    records_.erase(finished_.front());
    finished_.pop_front();
  }
}

void ExportJobs::changed() {
  ++version_;
  change_.notify_all();
}

}  // namespace colonflat::server
