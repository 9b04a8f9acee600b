#include "server/http/exam_registrations.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/exam/series_registration.hpp"
#include "server/http/problem.hpp"
#include "server/store/content_version.hpp"

namespace colonflat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json steps_json(const std::vector<exam::RegistrationStep>& steps) {
  json out = json::array();
  for (const exam::RegistrationStep& s : steps)
    out.push_back({{"name", s.name}, {"residual_mm", s.residual_mm}, {"seconds", s.seconds}});
  return out;
}

std::shared_ptr<const exam::SeriesRegistration> read_registration(const fs::path& file) {
  const json doc = json::parse(read_file_bytes(file), nullptr, false);
  if (doc.is_discarded()) throw IoError(file.filename().string() + ": not JSON");
  return std::make_shared<const exam::SeriesRegistration>(exam::SeriesRegistration::from_json(doc));
}

// What a registration that is not done says to a request that needs it.
std::string not_done(const SeriesPair& pair, const std::optional<RegistrationRecord>& r) {
  std::string what = "the registration of series " + pair.a + " and " + pair.b + " is ";
  if (!r) return what + "not queued yet";
  what += to_string(r->status);
  if (r->status == RegistrationStatus::kRunning)
    what += " (" + r->stage + ", " + std::to_string(std::lround(100 * r->progress)) + " %)";
  if (r->status == RegistrationStatus::kFailed && r->error.contains("detail"))
    what += ": " + r->error["detail"].get<std::string>();
  return what + "; corresponding points need it done";
}

}  // namespace

std::string exam_id_of(const std::string& study_instance_uid) {
  return sha256_hex(study_instance_uid).substr(0, 16);
}

std::vector<SeriesPair> Exam::pairs() const {
  std::vector<SeriesPair> out;
  for (size_t i = 0; i < series.size(); ++i)
    for (size_t j = i + 1; j < series.size(); ++j) out.push_back({series[i].id, series[j].id});
  return out;
}

SeriesPair Exam::pair_of(const std::string& x, const std::string& y) const {
  for (const ExamSeries& s : series) {  // oldest first
    if (s.id == x) return {x, y};
    if (s.id == y) return {y, x};
  }
  throw NotFound("exam '" + id + "' has neither series '" + x + "' nor '" + y + "'");
}

const ExamSeries& Exam::series_named(const std::string& id) const {
  std::string ids;
  for (const ExamSeries& s : series) {
    if (s.id == id) return s;
    ids += (ids.empty() ? "" : ", ") + s.id;
  }
  throw NotFound("exam '" + this->id + "' has no series '" + id + "' (its series: " + ids + ")");
}

ExamRegistrations::ExamRegistrations(const StudyStore& store, OpenStudies& studies)
    : store_(store),
      studies_(studies),
      jobs_([this](const RegistrationRecord& job,
                   const ProgressFn& progress) { return register_pair(job, progress); },
            [](std::exception_ptr error) { return problem_for(error).body; },
            [this](const RegistrationRecord& job) {
              std::error_code ec;
              fs::remove(file_of(job.exam_id, job.pair), ec);
            }) {}

std::optional<std::pair<std::string, ExamSeries>> ExamRegistrations::series_of(
    const StudyRecord& r) {
  const json summary = studies_.summary(r.id);  // read once, cached
  if (!summary.contains("input") || !summary["input"].is_object()) return std::nullopt;
  const json& input = summary["input"];
  const std::string uid = input.value("study_instance_uid", "");
  if (uid.empty()) return std::nullopt;  // a NIfTI or a mesh: no exam to belong to
  ExamSeries s;
  s.id = r.id;
  s.position = summary.value("position", "");
  s.series_description = input.value("series_description", "");
  s.created_ms = r.created_ms;
  return std::make_pair(uid, s);
}

std::vector<Exam> ExamRegistrations::list() {
  std::map<std::string, Exam> by_id;
  for (const StudyRecord& r : store_.list()) {
    if (r.status != StudyStatus::kReady) continue;
    const auto s = series_of(r);
    if (!s) continue;
    Exam& e = by_id[exam_id_of(s->first)];
    e.id = exam_id_of(s->first);
    e.study_instance_uid = s->first;
    e.series.push_back(s->second);
  }
  std::vector<Exam> out;
  for (auto& [id, e] : by_id) {
    std::sort(e.series.begin(), e.series.end(), [](const ExamSeries& a, const ExamSeries& b) {
      return a.created_ms != b.created_ms ? a.created_ms < b.created_ms : a.id < b.id;
    });
    out.push_back(std::move(e));
  }
  std::sort(out.begin(), out.end(), [](const Exam& a, const Exam& b) {
    return a.series.back().created_ms > b.series.back().created_ms;
  });
  return out;
}

Exam ExamRegistrations::get(const std::string& id) {
  for (Exam& e : list())
    if (e.id == id) return std::move(e);
  throw NotFound("no exam '" + id + "' (an exam is listed once one of its series is ready)");
}

void ExamRegistrations::recover() {
  for (const Exam& e : list()) {
    for (const SeriesPair& pair : e.pairs()) {
      const fs::path file = file_of(e.id, pair);
      try {
        const auto registration = read_registration(file);
        jobs_.set_done(e.id, pair, steps_json(registration->steps()));
        std::lock_guard lock(mutex_);
        cache_.emplace(pair, registration);
      } catch (const std::exception&) {
        jobs_.submit(e.id, pair);  // missing or unreadable: registered again
      }
    }
  }
}

void ExamRegistrations::study_ready(const std::string& id) {
  try {
    const auto r = store_.get(id);
    const auto s = r ? series_of(*r) : std::nullopt;
    if (!s) return;
    const Exam e = get(exam_id_of(s->first));
    for (const SeriesPair& pair : e.pairs())
      if (pair.has(id)) jobs_.submit(e.id, pair);
  } catch (const std::exception& e) {
    // Called on a study job's worker, which has nothing to fail: the exam shows no registration.
    std::cerr << "colonflat: study " << id << ": cannot queue its registrations: " << e.what()
              << "\n";
  }
}

void ExamRegistrations::forget(const std::string& id) {
  jobs_.forget(id);  // first: a running job's late result is now void
  {
    std::lock_guard lock(mutex_);
    std::erase_if(cache_, [&](const auto& entry) { return entry.first.has(id); });
    ++generation_;
  }
  std::error_code ec;
  for (const auto& exam : fs::directory_iterator(store_.data_dir() / "exams", ec)) {
    std::error_code ignored;
    for (const auto& file : fs::directory_iterator(exam.path(), ignored))
      if (file.path().filename().string().find("-" + id) != std::string::npos)
        fs::remove(file.path(), ignored);
  }
}

std::optional<RegistrationRecord> ExamRegistrations::state(const SeriesPair& pair) const {
  return jobs_.get(pair);
}

std::shared_ptr<const exam::SeriesRegistration> ExamRegistrations::registration(
    const SeriesPair& pair) {
  uint64_t generation = 0;
  {
    std::lock_guard lock(mutex_);
    if (const auto it = cache_.find(pair); it != cache_.end()) return it->second;
    generation = generation_;
  }
  const auto record = jobs_.get(pair);
  if (!record || record->status != RegistrationStatus::kDone) throw Conflict(not_done(pair, record));
  const fs::path file = file_of(record->exam_id, pair);
  if (!fs::exists(file))
    throw NotFound("the registration of series " + pair.a + " and " + pair.b + " is gone");
  const auto registration = read_registration(file);  // outside the lock: file I/O
  std::lock_guard lock(mutex_);
  if (generation == generation_) cache_.emplace(pair, registration);
  return registration;
}

fs::path ExamRegistrations::file_of(const std::string& exam_id, const SeriesPair& pair) const {
  return store_.data_dir() / "exams" / exam_id / ("registration-" + pair.a + "-" + pair.b + ".json");
}

json ExamRegistrations::register_pair(const RegistrationRecord& job,
                                      const ProgressFn& progress) const {
  const exam::SeriesRegistration registration =
      exam::register_series(store_.study_dir(job.pair.a), store_.study_dir(job.pair.b), progress);
  const fs::path file = file_of(job.exam_id, job.pair);
  fs::create_directories(file.parent_path());
  write_file_atomically(file, registration.to_json().dump());
  return steps_json(registration.steps());
}

}  // namespace colonflat::server
