#pragma once
// The service's durable index of studies and their precompute jobs: an embedded SQLite database
// (WAL mode, synchronous=FULL so an acknowledged write survives a crash) in DATA_DIR, with each
// study's files in DATA_DIR/studies/<id>/ (input/ as uploaded, study/ as run_precompute wrote it).
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace colonflat::server {

/// A study's job lifecycle: queued → running → ready | failed | cancelled (queued → cancelled
/// too), running → queued (a shutdown interrupted it), and any state → deleted, a tombstone that
/// lives until no job touches the study any more and its files go. Every transition is one
/// conditional UPDATE (… WHERE status IN (the states it may leave)): a late write from a job can
/// never undo a cancel or bring a deleted study back.
enum class StudyStatus { kQueued, kRunning, kReady, kFailed, kCancelled, kDeleted };
std::string to_string(StudyStatus status);

struct StudyRecord {
  std::string id;  ///< 16 lowercase hex digits, made by the store
  StudyStatus status = StudyStatus::kQueued;
  std::string stage;       ///< the precompute stage running now (or last)
  double progress = 0;     ///< 0 … 1
  std::string error;       ///< why it failed
  std::string input_name;  ///< the input's file or directory name under input/ (no patient data)
  int attempts = 0;        ///< precompute runs started
  int64_t created_ms = 0, updated_ms = 0;  ///< Unix time
};

/// A reader's finding on a study; the body is the API's JSON (point, label, size, author).
struct AnnotationRecord {
  std::string id;  ///< 16 hex digits
  std::string study_id;
  std::string body;  ///< JSON object text
  int64_t created_ms = 0, updated_ms = 0;
};

/// Milliseconds since the epoch (the records' clock).
int64_t now_ms();
/// 16 random hex digits: the ids of studies, annotations and exports (see StudyStore::valid_id).
std::string random_id();

class StudyStore {
 public:
  /// Opens (creating if needed) DATA_DIR/colonflat.sqlite and DATA_DIR/studies/. Throws IoError.
  explicit StudyStore(const std::filesystem::path& data_dir);
  ~StudyStore();
  StudyStore(const StudyStore&) = delete;
  StudyStore& operator=(const StudyStore&) = delete;

  /// A new queued study whose input is `input_name` under its input_dir (which the caller fills
  /// before queueing the job).
  StudyRecord create(const std::string& input_name);
  /// The record; deleted studies are gone already (nullopt), as in list().
  [[nodiscard]] std::optional<StudyRecord> get(const std::string& id) const;
  [[nodiscard]] std::vector<StudyRecord> list() const;  ///< newest first

  // The transitions: each true if it happened, false if the study was in no state it leaves.
  bool start(const std::string& id);  ///< queued → running; counts an attempt
  /// While running only: the stage and progress.
  bool set_progress(const std::string& id, const std::string& stage, double progress);
  bool set_ready(const std::string& id);                             ///< running → ready
  bool set_failed(const std::string& id, const std::string& error);  ///< running → failed
  bool cancel(const std::string& id);   ///< queued | running → cancelled
  bool requeue(const std::string& id);  ///< running → queued
  /// ready | failed | cancelled → queued, progress and error cleared: to flatten it again.
  bool queue_again(const std::string& id);
  bool mark_deleted(const std::string& id);  ///< any other state → deleted
  /// Removes a deleted study's record, annotations and files; false if it is not deleted (or
  /// another call removed it). Call it only when no job works on the study.
  bool remove_if_deleted(const std::string& id);
  /// mark_deleted, then remove_if_deleted: for a study no job can be working on (one that was
  /// never queued). False if there was none.
  bool remove(const std::string& id);

  /// Annotations, stored durably before these return (an acknowledged one survives a crash).
  AnnotationRecord add_annotation(const std::string& study_id, const std::string& body);
  [[nodiscard]] std::vector<AnnotationRecord> annotations(const std::string& study_id) const;
  [[nodiscard]] std::optional<AnnotationRecord> annotation(const std::string& study_id,
                                                           const std::string& id) const;
  bool update_annotation(const std::string& study_id, const std::string& id,
                         const std::string& body);
  bool remove_annotation(const std::string& study_id, const std::string& id);

  /// After a restart: studies left running go back to the queue, or fail after two attempts;
  /// deleted ones are removed; returns the ids of every queued study, oldest first, for the job
  /// runner.
  std::vector<std::string> recover();

  [[nodiscard]] std::filesystem::path input_dir(const std::string& id) const;
  [[nodiscard]] std::filesystem::path study_dir(const std::string& id) const;
  [[nodiscard]] const std::filesystem::path& data_dir() const { return data_dir_; }

  /// A well-formed id (what create makes): the only request text ever used in a path.
  static bool valid_id(const std::string& id);

 private:
  void exec(const std::string& sql) const;
  // UPDATE … SET set_clause WHERE id = ? AND status IN (from); whether a row changed.
  bool transition(const std::string& id, const std::string& from, const std::string& set_clause,
                  const std::vector<std::string>& values = {}) const;

  std::filesystem::path data_dir_;
  sqlite3* db_ = nullptr;
  mutable std::mutex mutex_;
};

}  // namespace colonflat::server
