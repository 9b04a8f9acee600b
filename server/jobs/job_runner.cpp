#include "server/jobs/job_runner.hpp"

#include <algorithm>
#include <filesystem>

#include "core/common/errors.hpp"

namespace colonflat::server {

namespace {

// Thrown from the progress callback to stop a job between two of its reports.
struct Interrupted {
  bool shutdown = false;
};

}  // namespace

JobRunner::JobRunner(StudyStore& store, int workers, Job job, Hook hook, Ready ready)
    : store_(store), job_(std::move(job)), hook_(std::move(hook)), ready_(std::move(ready)) {
  for (int i = 0; i < std::max(1, workers); ++i) workers_.emplace_back([this] { work(); });
}

JobRunner::~JobRunner() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  change_.notify_all();
  for (auto& t : workers_) t.join();
}

// The increment under the mutex: a waiter that found no change yet holds it until it sleeps, so
// the notification cannot fall between its check and its wait.
void JobRunner::changed() {
  if (hook_) hook_("before notify", {});
  {
    std::lock_guard lock(mutex_);
    ++version_;
  }
  change_.notify_all();
}

void JobRunner::enqueue(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(id);
  }
  wake_.notify_one();
  changed();
}

bool JobRunner::cancel(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    const auto it = std::find(queue_.begin(), queue_.end(), id);
    if (it != queue_.end()) queue_.erase(it);
    if (running_.count(id)) cancelled_.insert(id);
  }
  const bool cancelled = store_.cancel(id);
  if (cancelled) changed();
  return cancelled;
}

void JobRunner::remove_deleted(const std::string& id) {
  bool running = false;
  {
    std::lock_guard lock(mutex_);
    const auto it = std::find(queue_.begin(), queue_.end(), id);
    if (it != queue_.end()) queue_.erase(it);
    running = running_.count(id) > 0;
    if (running) cancelled_.insert(id);
  }
  // Else the worker removes it after its last write (work()); both may try: one succeeds.
  if (!running) store_.remove_if_deleted(id);
  changed();
}

uint64_t JobRunner::wait_for_change(uint64_t since, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::unique_lock lock(mutex_);
  while (version_.load() <= since && !stopping_) {
    if (hook_) hook_("before wait", {});
    if (change_.wait_until(lock, deadline) == std::cv_status::timeout) break;
  }
  return version_.load();
}

size_t JobRunner::queue_depth() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

void JobRunner::work() {
  for (;;) {
    std::string id;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      id = queue_.front();
      queue_.pop_front();
      running_.insert(id);
    }
    run(id);
    {
      std::lock_guard lock(mutex_);
      running_.erase(id);
      cancelled_.erase(id);
    }
    store_.remove_if_deleted(id);  // deleted while it ran: its files go after its last write
    changed();
  }
}

// A cancelled or deleted study keeps no output of a job that finished anyway.
void JobRunner::discard_output(const std::string& id) {
  std::error_code ec;
  std::filesystem::remove_all(store_.study_dir(id), ec);
}

void JobRunner::run(const std::string& id) {
  const auto record = store_.get(id);
  if (!record) return;  // deleted meanwhile
  if (hook_) hook_("before start", id);
  if (!store_.start(id)) return;  // cancelled or deleted while queued
  changed();
  const ProgressFn progress = [&](std::string_view stage, double fraction) {
    {
      std::lock_guard lock(mutex_);
      if (stopping_) throw Interrupted{true};
      if (cancelled_.count(id)) throw Interrupted{false};
    }
    if (!store_.set_progress(id, std::string(stage), fraction)) throw Interrupted{false};
    changed();
  };
  try {
    job_(*record, progress);
    if (hook_) hook_("before ready", id);
    if (!store_.set_ready(id))
      discard_output(id);
    else if (ready_)
      ready_(id);
  } catch (const Interrupted& i) {
    if (!(i.shutdown && store_.requeue(id))) discard_output(id);  // a shutdown runs it again
  } catch (const Error& e) {
    store_.set_failed(id, e.what());
  } catch (const std::bad_alloc&) {
    store_.set_failed(id, "out of memory");
  } catch (const std::exception& e) {
    store_.set_failed(id, std::string("internal error: ") + e.what());
  }
}

}  // namespace colonflat::server
