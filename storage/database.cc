#include "storage/database.h"

#include <sqlite3.h>

#include <vector>

namespace myolive::storage {

namespace {

[[noreturn]] void Throw(sqlite3* db, const std::string& what) {
  throw DatabaseError(what + ": " + (db ? sqlite3_errmsg(db) : "out of memory"));
}

// Migration i takes the schema from version i to i + 1. Never edit one that has shipped: add
// the next.
const std::vector<const char*>& Migrations() {
  static const std::vector<const char*> m = {
      // 0 → 1: subjects, calibrations, sessions, trials, raw and result frames, events,
      // annotations, users.
      R"sql(
CREATE TABLE users (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  role TEXT NOT NULL CHECK (role IN ('admin', 'operator', 'reviewer')),
  password_hash TEXT NOT NULL,
  created TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')));
CREATE TABLE subjects (
  id INTEGER PRIMARY KEY,
  code TEXT NOT NULL UNIQUE,
  mass REAL, height REAL, notes TEXT NOT NULL DEFAULT '',
  created TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')));
CREATE TABLE calibrations (
  id INTEGER PRIMARY KEY,
  subject_id INTEGER NOT NULL REFERENCES subjects(id) ON DELETE CASCADE,
  subject BLOB NOT NULL,            -- myolive.v1.Subject: scale factors, marker offsets, mass
  model TEXT NOT NULL, model_version TEXT NOT NULL, protocol TEXT NOT NULL,
  created TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')));
CREATE INDEX calibrations_subject ON calibrations(subject_id, id);
CREATE TABLE sessions (
  id INTEGER PRIMARY KEY,
  subject_id INTEGER REFERENCES subjects(id) ON DELETE RESTRICT,
  operator TEXT NOT NULL DEFAULT '', notes TEXT NOT NULL DEFAULT '',
  created TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')));
CREATE TABLE trials (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  started REAL, ended REAL,         -- s, source clock
  camera_rate REAL, filter TEXT NOT NULL DEFAULT 'ekf-k', settings TEXT NOT NULL DEFAULT '{}',
  model_hash TEXT NOT NULL DEFAULT '', frames INTEGER NOT NULL DEFAULT 0,
  created TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')));
CREATE INDEX trials_session ON trials(session_id);
-- Raw inputs (myolive.v1.RawFrame) and results (myolive.v1.Frame), one row per camera frame.
CREATE TABLE raw_frames (
  trial_id INTEGER NOT NULL REFERENCES trials(id) ON DELETE CASCADE,
  number INTEGER NOT NULL, time REAL NOT NULL, data BLOB NOT NULL,
  PRIMARY KEY (trial_id, number)) WITHOUT ROWID;
CREATE TABLE result_frames (
  trial_id INTEGER NOT NULL REFERENCES trials(id) ON DELETE CASCADE,
  number INTEGER NOT NULL, time REAL NOT NULL, data BLOB NOT NULL,
  PRIMARY KEY (trial_id, number)) WITHOUT ROWID;
CREATE TABLE events (
  id INTEGER PRIMARY KEY,
  trial_id INTEGER REFERENCES trials(id) ON DELETE CASCADE,
  time REAL, kind TEXT NOT NULL, message TEXT NOT NULL DEFAULT '',
  created TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')));
CREATE TABLE annotations (
  id INTEGER PRIMARY KEY,
  trial_id INTEGER NOT NULL REFERENCES trials(id) ON DELETE CASCADE,
  time REAL NOT NULL, text TEXT NOT NULL, author TEXT NOT NULL DEFAULT '');
)sql",
      // 1 → 2: login sessions and API tokens (hashes only), and the append-only audit log.
      R"sql(
CREATE TABLE tokens (
  hash TEXT PRIMARY KEY,            -- SHA-256 of the token, hex
  user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE,
  kind TEXT NOT NULL CHECK (kind IN ('session', 'api')),
  label TEXT NOT NULL DEFAULT '',
  expires REAL NOT NULL,            -- unix time, s
  created TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')));
CREATE TABLE audit_log (
  id INTEGER PRIMARY KEY,
  at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  user TEXT NOT NULL, action TEXT NOT NULL, detail TEXT NOT NULL DEFAULT '');
CREATE TRIGGER audit_log_no_update BEFORE UPDATE ON audit_log
  BEGIN SELECT RAISE(ABORT, 'the audit log is append-only'); END;
CREATE TRIGGER audit_log_no_delete BEFORE DELETE ON audit_log
  BEGIN SELECT RAISE(ABORT, 'the audit log is append-only'); END;
)sql",
      // 2 → 3: reprocessed trials (results of another trial's raw frames) and their progress.
      R"sql(
ALTER TABLE trials ADD COLUMN source_trial INTEGER REFERENCES trials(id) ON DELETE CASCADE;
ALTER TABLE trials ADD COLUMN state TEXT NOT NULL DEFAULT 'done';  -- 'processing', 'done', 'failed: …'
)sql",
  };
  return m;
}

}  // namespace

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db) {
  if (sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr) != SQLITE_OK)
    Throw(db_, "cannot prepare '" + std::string(sql.substr(0, 60)) + "'");
}
Statement::~Statement() { sqlite3_finalize(stmt_); }
Statement::Statement(Statement&& o) noexcept : db_(o.db_), stmt_(o.stmt_) { o.stmt_ = nullptr; }

#define MYOLIVE_BIND(call)                                   \
  if ((call) != SQLITE_OK) Throw(db_, "cannot bind parameter " + std::to_string(i)); \
  return *this

Statement& Statement::Bind(int i, int64_t v) { MYOLIVE_BIND(sqlite3_bind_int64(stmt_, i, v)); }
Statement& Statement::Bind(int i, double v) { MYOLIVE_BIND(sqlite3_bind_double(stmt_, i, v)); }
Statement& Statement::Bind(int i, std::string_view t) {
  MYOLIVE_BIND(sqlite3_bind_text(stmt_, i, t.data(), static_cast<int>(t.size()), SQLITE_TRANSIENT));
}
Statement& Statement::BindBlob(int i, const void* data, size_t size) {
  MYOLIVE_BIND(sqlite3_bind_blob64(stmt_, i, data, size, SQLITE_TRANSIENT));
}
Statement& Statement::BindNull(int i) { MYOLIVE_BIND(sqlite3_bind_null(stmt_, i)); }
#undef MYOLIVE_BIND

bool Statement::Step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  Throw(db_, "statement failed");
}
void Statement::Reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}
int64_t Statement::Int(int c) const { return sqlite3_column_int64(stmt_, c); }
double Statement::Double(int c) const { return sqlite3_column_double(stmt_, c); }
std::string Statement::Text(int c) const {
  const auto* p = sqlite3_column_text(stmt_, c);
  return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(stmt_, c)) : std::string();
}
std::string Statement::Blob(int c) const {
  const void* p = sqlite3_column_blob(stmt_, c);
  return p ? std::string(static_cast<const char*>(p), sqlite3_column_bytes(stmt_, c)) : std::string();
}
bool Statement::IsNull(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }

Database::Database(const std::string& path) : Database(path, kSchemaVersion) {}

Database::Database(const std::string& path, int target) : path_(path) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw DatabaseError(path + ": cannot open the database: " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  try {
    Exec("PRAGMA foreign_keys = ON");
    if (path != ":memory:") Exec("PRAGMA journal_mode = WAL");
    Exec("PRAGMA synchronous = NORMAL");  // WAL: durable at each checkpoint, consistent always
    if (schema_version() > kSchemaVersion)
      throw DatabaseError(path + ": schema version " + std::to_string(schema_version()) +
                          " is newer than this server's " + std::to_string(kSchemaVersion));
    Migrate(target);
  } catch (...) {
    sqlite3_close(db_);
    throw;
  }
}

Database::~Database() { sqlite3_close(db_); }

Database Database::OpenAtVersion(const std::string& path, int version) { return Database(path, version); }

int Database::schema_version() {
  Statement s = Prepare("PRAGMA user_version");
  s.Step();
  return static_cast<int>(s.Int(0));
}

void Database::Migrate(int target) {
  for (int v = schema_version(); v < target; ++v)
    Transaction([&] {
      Exec(Migrations().at(v));
      Exec("PRAGMA user_version = " + std::to_string(v + 1));
    });
}

void Database::Exec(std::string_view sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, std::string(sql).c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw DatabaseError(path_ + ": " + msg);
  }
}

int64_t Database::LastInsertId() const { return sqlite3_last_insert_rowid(db_); }
int Database::Changes() const { return sqlite3_changes(db_); }

void Database::Transaction(const std::function<void()>& f) {
  Exec("BEGIN IMMEDIATE");
  try {
    f();
    Exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

}  // namespace myolive::storage
