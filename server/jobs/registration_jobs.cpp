#include "server/jobs/registration_jobs.hpp"

#include <algorithm>

#include "server/jobs/background_priority.hpp"
#include "server/store/study_store.hpp"

namespace colonflat::server {
using nlohmann::json;

namespace {

// Thrown from the progress callback to stop a job between two of its reports.
struct Stopped {};

}  // namespace

std::string to_string(RegistrationStatus status) {
  switch (status) {
    case RegistrationStatus::kQueued:
      return "queued";
    case RegistrationStatus::kRunning:
      return "running";
    case RegistrationStatus::kDone:
      return "done";
    case RegistrationStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

RegistrationJobs::RegistrationJobs(Work work, Describe describe, Discard discard)
    : work_(std::move(work)),
      describe_(std::move(describe)),
      discard_(std::move(discard)),
      worker_([this] { this->work(); }) {}

RegistrationJobs::~RegistrationJobs() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  change_.notify_all();
  worker_.join();
}

void RegistrationJobs::submit(const std::string& exam_id, const SeriesPair& pair) {
  {
    std::lock_guard lock(mutex_);
    RegistrationRecord r;
    r.exam_id = exam_id;
    r.pair = pair;
    r.updated_ms = now_ms();
    r.ticket = ++tickets_;
    records_[pair] = r;
    if (std::find(queue_.begin(), queue_.end(), pair) == queue_.end()) queue_.push_back(pair);
    changed();
  }
  wake_.notify_one();
}

void RegistrationJobs::set_done(const std::string& exam_id, const SeriesPair& pair, json steps) {
  std::lock_guard lock(mutex_);
  RegistrationRecord r;
  r.exam_id = exam_id;
  r.pair = pair;
  r.status = RegistrationStatus::kDone;
  r.progress = 1;
  r.steps = std::move(steps);
  r.updated_ms = now_ms();
  r.ticket = ++tickets_;
  records_[pair] = r;
  changed();
}

std::optional<RegistrationRecord> RegistrationJobs::get(const SeriesPair& pair) const {
  std::lock_guard lock(mutex_);
  const auto it = records_.find(pair);
  if (it == records_.end()) return std::nullopt;
  return it->second;
}

void RegistrationJobs::forget(const std::string& id) {
  std::lock_guard lock(mutex_);
  std::erase_if(records_, [&](const auto& entry) { return entry.first.has(id); });
  std::erase_if(queue_, [&](const SeriesPair& p) { return p.has(id); });
  changed();
}

uint64_t RegistrationJobs::version() const {
  std::lock_guard lock(mutex_);
  return version_;
}

uint64_t RegistrationJobs::wait_for_change(uint64_t since, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  change_.wait_for(lock, timeout, [&] { return version_ > since || stopping_; });
  return version_;
}

void RegistrationJobs::work() {
  lower_this_thread_priority();  // registrations are background work: readers' tiles go first
  for (;;) {
    SeriesPair pair;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      pair = queue_.front();
      queue_.pop_front();
    }
    run(pair);
  }
}

void RegistrationJobs::run(const SeriesPair& pair) {
  RegistrationRecord job;
  {
    std::lock_guard lock(mutex_);
    const auto it = records_.find(pair);
    if (it == records_.end()) return;
    if (!transition(pair, it->second.ticket, RegistrationStatus::kQueued,
                    RegistrationStatus::kRunning, [](RegistrationRecord&) {}))
      return;
    job = records_.at(pair);
  }
  const ProgressFn progress = [&](std::string_view stage, double fraction) {
    std::lock_guard lock(mutex_);
    if (stopping_ || !current(pair, job.ticket)) throw Stopped();
    RegistrationRecord& r = records_.at(pair);
    r.stage = std::string(stage);
    r.progress = std::clamp(fraction, 0.0, 1.0);
    r.updated_ms = now_ms();
    changed();
  };
  json steps;
  std::exception_ptr error;
  try {
    steps = work_(job, progress);
  } catch (const Stopped&) {
    discard_(job);  // whatever it stored belongs to no current record
    return;
  } catch (...) {
    error = std::current_exception();
  }
  // Described before taking the lock: describe_ may log.
  const json problem = error ? describe_(error) : json();
  bool committed = false;
  {
    std::lock_guard lock(mutex_);
    if (error)
      committed = transition(pair, job.ticket, RegistrationStatus::kRunning,
                             RegistrationStatus::kFailed,
                             [&](RegistrationRecord& r) { r.error = problem; });
    else
      committed = transition(pair, job.ticket, RegistrationStatus::kRunning,
                             RegistrationStatus::kDone, [&](RegistrationRecord& r) {
                               r.steps = std::move(steps);
                               r.progress = 1;
                             });
  }
  // Superseded or forgotten while it ran: its file is of an old flattening (I/O, no lock).
  if (!committed && !error) discard_(job);
}

bool RegistrationJobs::current(const SeriesPair& pair, uint64_t ticket) const {
  const auto it = records_.find(pair);
  return it != records_.end() && it->second.ticket == ticket;
}

bool RegistrationJobs::transition(const SeriesPair& pair, uint64_t ticket,
                                  RegistrationStatus from, RegistrationStatus to,
                                  const std::function<void(RegistrationRecord&)>& update) {
  if (!current(pair, ticket)) return false;
  RegistrationRecord& r = records_.at(pair);
  if (r.status != from) return false;
  r.status = to;
  r.updated_ms = now_ms();
  update(r);
  changed();
  return true;
}

void RegistrationJobs::changed() {
  ++version_;
  change_.notify_all();
}

}  // namespace colonflat::server
