#pragma once
// Study jobs on a bounded pool of worker threads, never on the HTTP threads. The store holds each
// job's state (StudyStatus: its transitions are conditional, so whichever of a job and a request
// acts second loses cleanly), so a restart picks up what was queued or interrupted
// (StudyStore::recover).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "core/common/progress.hpp"
#include "server/store/study_store.hpp"

namespace colonflat::server {

class JobRunner {
 public:
  /// A study's work (the service's: bring the input in, then run_precompute into its study_dir),
  /// reporting through `progress`, which throws to stop it (cancel, shutdown). Its
  /// colonflat::Error fails the study with the error's message.
  using Job = std::function<void(const StudyRecord& study, const ProgressFn& progress)>;
  /// For tests that force an interleaving: called on the worker at "before start" and "before
  /// ready" (the job's files are published, its state not yet), in wait_for_change at "before
  /// wait" (the mutex held, the wake-up condition just found false), and at "before notify"
  /// whenever a change is about to be announced.
  using Hook = std::function<void(std::string_view point, const std::string& id)>;
  /// Called on the worker once a study has become ready (its state written): what follows a
  /// flattening (an exam's registrations) starts there. It must not throw.
  using Ready = std::function<void(const std::string& id)>;

  /// Starts `workers` threads (at least 1) that run `job` on queued studies.
  JobRunner(StudyStore& store, int workers, Job job, Hook hook = {}, Ready ready = {});
  /// Stops taking jobs, interrupts the running ones (they go back to queued in the store, to run
  /// again after a restart) and joins the workers.
  ~JobRunner();
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  void enqueue(const std::string& id);
  /// Queued → cancelled at once; running → cancelled, the job stopping at its next progress
  /// report and its published files removed. False if the study was neither queued nor running.
  bool cancel(const std::string& id);
  /// After StudyStore::mark_deleted: removes the study's record and files now if no job works on
  /// it, else stops the job, whose worker removes them when it ends.
  void remove_deleted(const std::string& id);

  /// A counter that grows at every state or progress change of any job: for event streams.
  [[nodiscard]] uint64_t version() const { return version_.load(); }
  /// Waits until version() > since or the timeout passes; returns version().
  uint64_t wait_for_change(uint64_t since, std::chrono::milliseconds timeout);
  [[nodiscard]] size_t queue_depth() const;

 private:
  void work();
  void run(const std::string& id);
  void discard_output(const std::string& id);
  void changed();

  StudyStore& store_;
  Job job_;
  Hook hook_;
  Ready ready_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, change_;
  std::deque<std::string> queue_;
  std::set<std::string> running_, cancelled_;
  std::atomic<uint64_t> version_{0};  // changed under mutex_, so no waiter misses a change
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace colonflat::server
