#include "server/store/study_store.hpp"

#include <sqlite3.h>

#include <chrono>
#include <mutex>
#include <random>

#include "core/common/errors.hpp"

namespace colonflat::server {
namespace fs = std::filesystem;

int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string random_id() {
  static std::mutex mutex;
  static std::random_device device;
  std::lock_guard lock(mutex);
  std::uniform_int_distribution<int> hex(0, 15);
  std::string id(16, '0');
  for (char& c : id) c = "0123456789abcdef"[hex(device)];
  return id;
}

namespace {

StudyStatus status_from(const std::string& s) {
  if (s == "running") return StudyStatus::kRunning;
  if (s == "ready") return StudyStatus::kReady;
  if (s == "failed") return StudyStatus::kFailed;
  if (s == "cancelled") return StudyStatus::kCancelled;
  if (s == "deleted") return StudyStatus::kDeleted;
  return StudyStatus::kQueued;
}

// A prepared statement, finalized on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK)
      throw IoError(std::string("study store: ") + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  void bind(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.c_str(), int(v.size()), SQLITE_TRANSIENT);
  }
  void bind(int i, int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw IoError(std::string("study store: ") + sqlite3_errmsg(db_));
  }
  [[nodiscard]] std::string text(int c) const {
    const auto* t = sqlite3_column_text(stmt_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  [[nodiscard]] int64_t integer(int c) const { return sqlite3_column_int64(stmt_, c); }
  [[nodiscard]] double real(int c) const { return sqlite3_column_double(stmt_, c); }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

constexpr const char* kColumns =
    "id, status, stage, progress, error, input_name, attempts, created_ms, updated_ms";

StudyRecord record_of(const Statement& s) {
  StudyRecord r;
  r.id = s.text(0);
  r.status = status_from(s.text(1));
  r.stage = s.text(2);
  r.progress = s.real(3);
  r.error = s.text(4);
  r.input_name = s.text(5);
  r.attempts = int(s.integer(6));
  r.created_ms = s.integer(7);
  r.updated_ms = s.integer(8);
  return r;
}

}  // namespace

std::string to_string(StudyStatus status) {
  switch (status) {
    case StudyStatus::kQueued:
      return "queued";
    case StudyStatus::kRunning:
      return "running";
    case StudyStatus::kReady:
      return "ready";
    case StudyStatus::kFailed:
      return "failed";
    case StudyStatus::kCancelled:
      return "cancelled";
    case StudyStatus::kDeleted:
      return "deleted";
  }
  return "queued";
}

bool StudyStore::valid_id(const std::string& id) {
  if (id.size() != 16) return false;
  for (char c : id)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

StudyStore::StudyStore(const fs::path& data_dir) : data_dir_(data_dir) {
  std::error_code ec;
  fs::create_directories(data_dir / "studies", ec);
  if (ec) throw IoError(data_dir.string() + ": cannot create the data directory: " + ec.message());
  const fs::path db = data_dir / "colonflat.sqlite";
  if (sqlite3_open(db.c_str(), &db_) != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw IoError(db.string() + ": cannot open the study store: " + why);
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");
  exec(
      "CREATE TABLE IF NOT EXISTS studies (id TEXT PRIMARY KEY, status TEXT NOT NULL, "
      "stage TEXT NOT NULL DEFAULT '', progress REAL NOT NULL DEFAULT 0, error TEXT NOT NULL "
      "DEFAULT '', input_name TEXT NOT NULL, attempts INTEGER NOT NULL DEFAULT 0, created_ms "
      "INTEGER NOT NULL, updated_ms INTEGER NOT NULL)");
  exec(
      "CREATE TABLE IF NOT EXISTS annotations (id TEXT PRIMARY KEY, study_id TEXT NOT NULL, "
      "body TEXT NOT NULL, created_ms INTEGER NOT NULL, updated_ms INTEGER NOT NULL)");
  exec("CREATE INDEX IF NOT EXISTS annotations_by_study ON annotations (study_id)");
}

StudyStore::~StudyStore() { sqlite3_close(db_); }

void StudyStore::exec(const std::string& sql) const {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string why = error ? error : "unknown error";
    sqlite3_free(error);
    throw IoError("study store: " + why);
  }
}

StudyRecord StudyStore::create(const std::string& input_name) {
  std::lock_guard lock(mutex_);
  StudyRecord r;
  r.id = random_id();
  r.input_name = input_name;
  r.created_ms = r.updated_ms = now_ms();
  Statement s(db_,
              "INSERT INTO studies (id, status, input_name, created_ms, updated_ms) "
              "VALUES (?, 'queued', ?, ?, ?)");
  s.bind(1, r.id);
  s.bind(2, input_name);
  s.bind(3, r.created_ms);
  s.bind(4, r.updated_ms);
  s.step();
  return r;
}

std::optional<StudyRecord> StudyStore::get(const std::string& id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, std::string("SELECT ") + kColumns +
                       " FROM studies WHERE id = ? AND status != 'deleted'");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return record_of(s);
}

std::vector<StudyRecord> StudyStore::list() const {
  std::lock_guard lock(mutex_);
  Statement s(db_, std::string("SELECT ") + kColumns +
                       " FROM studies WHERE status != 'deleted' ORDER BY created_ms DESC");
  std::vector<StudyRecord> out;
  while (s.step()) out.push_back(record_of(s));
  return out;
}

bool StudyStore::transition(const std::string& id, const std::string& from,
                            const std::string& set_clause,
                            const std::vector<std::string>& values) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, "UPDATE studies SET " + set_clause +
                       ", updated_ms = ? WHERE id = ? AND status IN (" + from + ")");
  int i = 1;
  for (const auto& v : values) s.bind(i++, v);
  s.bind(i++, now_ms());
  s.bind(i, id);
  s.step();
  return sqlite3_changes(db_) > 0;
}

bool StudyStore::start(const std::string& id) {
  return transition(id, "'queued'", "status = 'running', attempts = attempts + 1, error = ''");
}
bool StudyStore::set_progress(const std::string& id, const std::string& stage, double progress) {
  return transition(id, "'running'", "stage = ?, progress = ?", {stage, std::to_string(progress)});
}
bool StudyStore::set_ready(const std::string& id) {
  return transition(id, "'running'", "status = 'ready', progress = 1, stage = 'done'");
}
bool StudyStore::set_failed(const std::string& id, const std::string& error) {
  return transition(id, "'running'", "status = 'failed', error = ?", {error});
}
bool StudyStore::cancel(const std::string& id) {
  return transition(id, "'queued', 'running'", "status = 'cancelled', error = 'cancelled'");
}
bool StudyStore::requeue(const std::string& id) {
  return transition(id, "'running'", "status = 'queued'");
}
bool StudyStore::queue_again(const std::string& id) {
  return transition(id, "'ready', 'failed', 'cancelled'",
                    "status = 'queued', stage = '', progress = 0, error = ''");
}
bool StudyStore::mark_deleted(const std::string& id) {
  return transition(id, "'queued', 'running', 'ready', 'failed', 'cancelled'",
                    "status = 'deleted'");
}

bool StudyStore::remove(const std::string& id) { return mark_deleted(id) && remove_if_deleted(id); }

bool StudyStore::remove_if_deleted(const std::string& id) {
  if (!valid_id(id)) return false;
  {
    std::lock_guard lock(mutex_);
    Statement s(db_, "DELETE FROM studies WHERE id = ? AND status = 'deleted'");
    s.bind(1, id);
    s.step();
    if (sqlite3_changes(db_) == 0) return false;
  }
  {
    std::lock_guard lock(mutex_);
    Statement s(db_, "DELETE FROM annotations WHERE study_id = ?");
    s.bind(1, id);
    s.step();
  }
  std::error_code ec;
  fs::remove_all(data_dir_ / "studies" / id, ec);
  return true;
}

namespace {

AnnotationRecord annotation_of(const Statement& s) {
  return {s.text(0), s.text(1), s.text(2), s.integer(3), s.integer(4)};
}

}  // namespace

AnnotationRecord StudyStore::add_annotation(const std::string& study_id, const std::string& body) {
  std::lock_guard lock(mutex_);
  AnnotationRecord a{random_id(), study_id, body, now_ms(), 0};
  a.updated_ms = a.created_ms;
  Statement s(db_, "INSERT INTO annotations VALUES (?, ?, ?, ?, ?)");
  s.bind(1, a.id);
  s.bind(2, study_id);
  s.bind(3, body);
  s.bind(4, a.created_ms);
  s.bind(5, a.updated_ms);
  s.step();
  return a;
}

std::vector<AnnotationRecord> StudyStore::annotations(const std::string& study_id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_,
              "SELECT id, study_id, body, created_ms, updated_ms FROM annotations WHERE study_id = "
              "? ORDER BY created_ms, id");
  s.bind(1, study_id);
  std::vector<AnnotationRecord> out;
  while (s.step()) out.push_back(annotation_of(s));
  return out;
}

std::optional<AnnotationRecord> StudyStore::annotation(const std::string& study_id,
                                                       const std::string& id) const {
  std::lock_guard lock(mutex_);
  Statement s(db_,
              "SELECT id, study_id, body, created_ms, updated_ms FROM annotations WHERE study_id = "
              "? AND id = ?");
  s.bind(1, study_id);
  s.bind(2, id);
  if (!s.step()) return std::nullopt;
  return annotation_of(s);
}

bool StudyStore::update_annotation(const std::string& study_id, const std::string& id,
                                   const std::string& body) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "UPDATE annotations SET body = ?, updated_ms = ? WHERE study_id = ? AND id = ?");
  s.bind(1, body);
  s.bind(2, now_ms());
  s.bind(3, study_id);
  s.bind(4, id);
  s.step();
  return sqlite3_changes(db_) > 0;
}

bool StudyStore::remove_annotation(const std::string& study_id, const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "DELETE FROM annotations WHERE study_id = ? AND id = ?");
  s.bind(1, study_id);
  s.bind(2, id);
  s.step();
  return sqlite3_changes(db_) > 0;
}

std::vector<std::string> StudyStore::recover() {
  {
    std::lock_guard lock(mutex_);
    exec(
        "UPDATE studies SET status = 'failed', error = 'the precompute was interrupted twice' "
        "WHERE status = 'running' AND attempts >= 2");
    exec("UPDATE studies SET status = 'queued' WHERE status = 'running'");
  }
  std::vector<std::string> deleted;  // a delete that the stop interrupted: finish it
  {
    std::lock_guard lock(mutex_);
    Statement s(db_, "SELECT id FROM studies WHERE status = 'deleted'");
    while (s.step()) deleted.push_back(s.text(0));
  }
  for (const auto& id : deleted) remove_if_deleted(id);
  std::vector<std::string> queued;
  {
    std::lock_guard lock(mutex_);
    Statement s(db_, "SELECT id FROM studies WHERE status = 'queued' ORDER BY created_ms");
    while (s.step()) queued.push_back(s.text(0));
  }
  // What an interrupted precompute left (its staging directory) goes; the input stays.
  for (const auto& id : queued) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(data_dir_ / "studies" / id, ec))
      if (entry.path().filename() != "input") fs::remove_all(entry.path(), ec);
  }
  return queued;
}

fs::path StudyStore::input_dir(const std::string& id) const {
  if (!valid_id(id)) throw InvalidInputError("not a study id: '" + id + "'");
  return data_dir_ / "studies" / id / "input";
}

fs::path StudyStore::study_dir(const std::string& id) const {
  if (!valid_id(id)) throw InvalidInputError("not a study id: '" + id + "'");
  return data_dir_ / "studies" / id / "study";
}

}  // namespace colonflat::server
