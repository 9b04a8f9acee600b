#pragma once
// Exams: the ready series (studies) that share one DICOM StudyInstanceUID — the supine, prone
// (and decubitus) scans of one CT colonography — and the registration of every pair of them.
// A series joins its exam when it is ready (the UID and position come from its study.json); when
// it does, every pair it makes with the exam's other series is registered in the background
// (RegistrationJobs), the result stored atomically in DATA_DIR/exams/<exam>/
// registration-<a>-<b>.json (SeriesRegistration::to_json) and read back once when first used.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "server/http/open_studies.hpp"
#include "server/jobs/registration_jobs.hpp"
#include "server/store/study_store.hpp"

namespace colonflat::exam {
class SeriesRegistration;
}  // namespace colonflat::exam

namespace colonflat::server {

/// The exam of a StudyInstanceUID: 16 hex digits of its SHA-256 (stable, and no UID in URLs).
[[nodiscard]] std::string exam_id_of(const std::string& study_instance_uid);

struct ExamSeries {
  std::string id;        ///< the study id
  std::string position;  ///< DICOM PatientPosition, "" unknown
  std::string series_description;
  int64_t created_ms = 0;
};

struct Exam {
  std::string id, study_instance_uid;
  std::vector<ExamSeries> series;  ///< oldest first: the order of every pair

  /// Every pair of series, each earlier one with each later one.
  [[nodiscard]] std::vector<SeriesPair> pairs() const;
  /// The pair of two of its series, in the pair's order (the earlier series first).
  [[nodiscard]] SeriesPair pair_of(const std::string& x, const std::string& y) const;
  /// The series `id`; NotFound naming the exam's series when it has none.
  [[nodiscard]] const ExamSeries& series_named(const std::string& id) const;
};

class ExamRegistrations {
 public:
  ExamRegistrations(const StudyStore& store, OpenStudies& studies);

  /// Every exam of the ready studies, newest first.
  [[nodiscard]] std::vector<Exam> list();
  /// The exam `id`; NotFound when no ready series has it.
  [[nodiscard]] Exam get(const std::string& id);
  /// After a restart: the stored registrations are done, the missing ones are queued.
  void recover();
  /// Study `id` has just become ready: registers it with each other series of its exam.
  void study_ready(const std::string& id);
  /// Study `id` changes or goes: its registrations (records, files, cached maps) are dropped.
  void forget(const std::string& id);

  /// The pair's job record; nullopt when none was submitted yet.
  [[nodiscard]] std::optional<RegistrationRecord> state(const SeriesPair& pair) const;
  /// The pair's registration, read once from its file; Conflict while it is not done (saying
  /// what it is), NotFound if its file went.
  std::shared_ptr<const exam::SeriesRegistration> registration(const SeriesPair& pair);

  [[nodiscard]] uint64_t version() const { return jobs_.version(); }
  void wait_for_change(uint64_t since) {
    jobs_.wait_for_change(since, std::chrono::milliseconds(1000));
  }

 private:
  // The exam identity of a ready study from its study.json summary; nullopt without a UID.
  std::optional<std::pair<std::string, ExamSeries>> series_of(const StudyRecord& r);
  [[nodiscard]] std::filesystem::path file_of(const std::string& exam_id,
                                              const SeriesPair& pair) const;
  nlohmann::json register_pair(const RegistrationRecord& job, const ProgressFn& progress) const;

  const StudyStore& store_;
  OpenStudies& studies_;
  mutable std::mutex mutex_;
  std::map<SeriesPair, std::shared_ptr<const exam::SeriesRegistration>> cache_;
  uint64_t generation_ = 0;  // bumped by forget: a read begun before it is not cached
  RegistrationJobs jobs_;    // last: its worker uses everything above
};

}  // namespace colonflat::server
