#pragma once
// Precompute jobs on a bounded pool of worker threads, never on the HTTP threads. The store holds
// each job's state, so a restart picks up what was queued or interrupted (StudyStore::recover).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/study/precompute.hpp"
#include "server/store/study_store.hpp"

namespace colonflat::server {

class JobRunner {
 public:
  /// Runs on the worker before the precompute, to bring the study's input into its input_dir
  /// (e.g. retrieve a series from a PACS); reports through `progress` like a precompute stage
  /// (which may throw to cancel). Its colonflat::Error fails the job with the error's message.
  using PrepareInput = std::function<void(const std::string& id, const ProgressFn& progress)>;

  /// Starts `workers` threads (at least 1) that run `prepare` (if any), then run_precompute, on
  /// queued studies.
  JobRunner(StudyStore& store, int workers, PrecomputeOptions options = {},
            PrepareInput prepare = {});
  /// Stops taking jobs, interrupts the running ones (they stay queued in the store, to run again
  /// after a restart) and joins the workers.
  ~JobRunner();
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  void enqueue(const std::string& id);
  /// A queued job leaves the queue; a running one stops at its next progress report. The study
  /// is marked failed ("cancelled"). False if the study has no queued or running job.
  bool cancel(const std::string& id);

  /// A counter that grows at every state or progress change of any job: for event streams.
  [[nodiscard]] uint64_t version() const { return version_.load(); }
  /// Waits until version() > since or the timeout passes; returns version().
  uint64_t wait_for_change(uint64_t since, std::chrono::milliseconds timeout);
  [[nodiscard]] size_t queue_depth() const;

 private:
  void work();
  void run(const std::string& id);
  void changed();

  StudyStore& store_;
  PrecomputeOptions options_;
  PrepareInput prepare_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, change_;
  std::deque<std::string> queue_;
  std::set<std::string> running_, cancelled_;
  std::atomic<uint64_t> version_{0};
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace colonflat::server
