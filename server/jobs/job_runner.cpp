#include "server/jobs/job_runner.hpp"

#include <algorithm>
#include <iostream>

#include "core/common/errors.hpp"

namespace colonflat::server {

namespace {

// Thrown from the progress callback to stop a precompute between two of its reports.
struct Interrupted {
  bool shutdown = false;
};

}  // namespace

JobRunner::JobRunner(StudyStore& store, int workers, PrecomputeOptions options,
                     PrepareInput prepare)
    : store_(store), options_(std::move(options)), prepare_(std::move(prepare)) {
  for (int i = 0; i < std::max(1, workers); ++i) workers_.emplace_back([this] { work(); });
}

JobRunner::~JobRunner() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

void JobRunner::changed() {
  ++version_;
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
  bool found = false;
  {
    std::lock_guard lock(mutex_);
    const auto it = std::find(queue_.begin(), queue_.end(), id);
    if (it != queue_.end()) {
      queue_.erase(it);
      found = true;
    } else if (running_.count(id)) {
      cancelled_.insert(id);
      found = true;
    }
  }
  if (found) {
    store_.set_failed(id, "cancelled");
    changed();
  }
  return found;
}

uint64_t JobRunner::wait_for_change(uint64_t since, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  change_.wait_for(lock, timeout, [&] { return version_.load() > since || stopping_; });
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
    changed();
  }
}

void JobRunner::run(const std::string& id) {
  const auto record = store_.get(id);
  if (!record) return;  // deleted meanwhile
  store_.set_running(id);
  changed();
  const ProgressFn progress = [&](std::string_view stage, double fraction) {
    {
      std::lock_guard lock(mutex_);
      if (stopping_) throw Interrupted{true};
      if (cancelled_.count(id)) throw Interrupted{false};
    }
    store_.set_progress(id, std::string(stage), fraction);
    changed();
  };
  try {
    if (prepare_) prepare_(id, progress);
    run_precompute(store_.input_dir(id) / record->input_name, store_.study_dir(id), options_,
                   progress);
    store_.set_ready(id);
  } catch (const Interrupted& i) {
    if (i.shutdown) store_.set_queued(id);  // runs again after the restart
  } catch (const Error& e) {
    store_.set_failed(id, e.what());
  } catch (const std::bad_alloc&) {
    store_.set_failed(id, "out of memory");
  } catch (const std::exception& e) {
    store_.set_failed(id, std::string("internal error: ") + e.what());
  }
}

}  // namespace colonflat::server
