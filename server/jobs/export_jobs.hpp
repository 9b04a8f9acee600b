#pragma once
// Exports of ready studies to a PACS as jobs: a request queues one and is answered at once (202);
// a worker renders, writes and sends it (STOW-RS) while the record shows its stage and progress.
// Each export's state moves queued → running → done | failed, every transition conditional on
// the state it leaves. Records live in memory (an export is cheap to ask again after a restart);
// the newest `kept` finished ones are kept.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/common/progress.hpp"

namespace colonflat::server {

/// What a stopped export fails with (through Describe): the service shut down while it waited or
/// ran.
struct ExportStopped : std::runtime_error {
  ExportStopped() : std::runtime_error("the service stopped before the export finished") {}
};

enum class ExportStatus { kQueued, kRunning, kDone, kFailed };
std::string to_string(ExportStatus status);

struct ExportRecord {
  std::string id, study_id;
  std::string server;  ///< the configured PACS it goes to
  ExportStatus status = ExportStatus::kQueued;
  std::string stage;
  double progress = 0;
  nlohmann::json result;  ///< when done: what the PACS stored (the work's return value)
  nlohmann::json error;   ///< when failed: the problem (describe's value)
  int64_t created_ms = 0, updated_ms = 0;
};

class ExportJobs {
 public:
  /// Renders, writes and sends one export, reporting through `progress`, which throws to stop it
  /// at shutdown; returns what the PACS stored.
  using Work = std::function<nlohmann::json(const ExportRecord& job, const ProgressFn& progress)>;
  /// The problem document of a failed export (an HTTP service gives its problem+json body).
  using Describe = std::function<nlohmann::json(std::exception_ptr error)>;

  /// Starts `workers` threads (at least 1) running `work` on submitted exports.
  ExportJobs(int workers, Work work, Describe describe, size_t kept = 1000);
  /// Stops: the queued and running exports fail ("the service stopped"); joins the workers.
  ~ExportJobs();
  ExportJobs(const ExportJobs&) = delete;
  ExportJobs& operator=(const ExportJobs&) = delete;

  /// A new queued export of `study_id` to `server`.
  ExportRecord submit(const std::string& study_id, const std::string& server);
  [[nodiscard]] std::optional<ExportRecord> get(const std::string& study_id,
                                                const std::string& id) const;
  [[nodiscard]] std::vector<ExportRecord> list(
      const std::string& study_id) const;  ///< newest first

  /// A counter that grows at every change of any export: for event streams.
  [[nodiscard]] uint64_t version() const;
  /// Waits until version() > since or the timeout passes; returns version().
  uint64_t wait_for_change(uint64_t since, std::chrono::milliseconds timeout);

 private:
  void work();
  void run(const std::string& id);
  // Moves `id` from `from` to `to` with `update` applied, if it is in `from`; needs mutex_.
  bool transition(const std::string& id, ExportStatus from, ExportStatus to,
                  const std::function<void(ExportRecord&)>& update);
  void forget_old();  // needs mutex_
  void changed();     // needs mutex_

  Work work_;
  Describe describe_;
  size_t kept_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, change_;
  std::map<std::string, ExportRecord> records_;
  std::deque<std::string> queue_, finished_;  // finished_: oldest first
  uint64_t version_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace colonflat::server
