#pragma once
// The registrations of an exam's series, as background jobs on one worker: a pair of ready
// series is submitted when the later one becomes ready, and the record shows its stage and
// progress while it runs. Each record moves queued → running → done | failed, every transition
// conditional on the state it leaves and on the submission (ticket) it belongs to: a pair
// submitted again (a series flattened again) or forgotten (a series deleted) while its job runs
// makes that job's late result void. Records live in memory; the registration itself is the
// work's file, and a restart finds the done ones there (set_done).
#include <chrono>
#include <compare>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "core/common/progress.hpp"

namespace colonflat::server {

enum class RegistrationStatus { kQueued, kRunning, kDone, kFailed };
std::string to_string(RegistrationStatus status);

/// Two series (study ids) of one exam: `a` the earlier, whose points a_to_b carries to `b`.
struct SeriesPair {
  std::string a, b;
  auto operator<=>(const SeriesPair&) const = default;
  [[nodiscard]] bool has(const std::string& id) const { return a == id || b == id; }
};

struct RegistrationRecord {
  std::string exam_id;
  SeriesPair pair;
  RegistrationStatus status = RegistrationStatus::kQueued;
  std::string stage;
  double progress = 0;
  nlohmann::json steps;  ///< when done: the work's account of its steps
  nlohmann::json error;  ///< when failed: the problem (describe's value)
  int64_t updated_ms = 0;
  uint64_t ticket = 0;  ///< the submission this record is
};

class RegistrationJobs {
 public:
  /// Registers the pair and stores the result, reporting through `progress` (which throws to
  /// stop it: a shutdown, or the record went stale); returns the steps' account.
  using Work =
      std::function<nlohmann::json(const RegistrationRecord& job, const ProgressFn& progress)>;
  /// The problem document of a failed registration.
  using Describe = std::function<nlohmann::json(std::exception_ptr error)>;
  /// Removes what a job whose record went stale stored (its result is of an old flattening).
  using Discard = std::function<void(const RegistrationRecord& job)>;

  RegistrationJobs(Work work, Describe describe, Discard discard);
  /// Stops the worker; a running job is interrupted at its next progress report (its pair is
  /// registered again after a restart, as its file is missing).
  ~RegistrationJobs();
  RegistrationJobs(const RegistrationJobs&) = delete;
  RegistrationJobs& operator=(const RegistrationJobs&) = delete;

  /// Queues the pair afresh; a queued or running registration of it is superseded.
  void submit(const std::string& exam_id, const SeriesPair& pair);
  /// Records a registration found stored (after a restart) as done with `steps`.
  void set_done(const std::string& exam_id, const SeriesPair& pair, nlohmann::json steps);
  [[nodiscard]] std::optional<RegistrationRecord> get(const SeriesPair& pair) const;
  /// Drops every pair with series `id`: its running job's result is discarded.
  void forget(const std::string& id);

  /// A counter that grows at every change of any registration: for event streams.
  [[nodiscard]] uint64_t version() const;
  /// Waits until version() > since or the timeout passes; returns version().
  uint64_t wait_for_change(uint64_t since, std::chrono::milliseconds timeout);

 private:
  void work();
  void run(const SeriesPair& pair);
  // Applies `update` to the pair's record if it is still submission `ticket` in state `from`;
  // needs mutex_.
  bool transition(const SeriesPair& pair, uint64_t ticket, RegistrationStatus from,
                  RegistrationStatus to, const std::function<void(RegistrationRecord&)>& update);
  [[nodiscard]] bool current(const SeriesPair& pair, uint64_t ticket) const;  // needs mutex_
  void changed();                                                             // needs mutex_

  Work work_;
  Describe describe_;
  Discard discard_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, change_;
  std::map<SeriesPair, RegistrationRecord> records_;
  std::deque<SeriesPair> queue_;
  uint64_t version_ = 0, tickets_ = 0;
  bool stopping_ = false;
  std::thread worker_;  // last: starts once everything above exists
};

}  // namespace colonflat::server
