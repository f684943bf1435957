#include "storage/database.h"

#include <sqlite3.h>

#include <cstring>

namespace myolive::storage {

namespace {

[[noreturn]] void Throw(sqlite3* db, const std::string& what) {
  throw DatabaseError(what + ": " + (db ? sqlite3_errmsg(db) : "out of memory"));
}

// Migration i takes the schema from version i to i + 1. Never edit one that has shipped: add
// the next (and its PostgreSQL twin in postgres.cc).
const char* const kSqliteMigrations[] = {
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
      // 3 → 4: the archive (archive issue): the lab's identity, where pushed rows came from, and
      // which trials this lab has pushed. A recording in progress is in state 'recording'.
      R"sql(
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
INSERT INTO meta (key, value) VALUES ('origin', lower(hex(randomblob(16))));
ALTER TABLE sessions ADD COLUMN origin TEXT;   -- '<lab>/s<id>' in an archive; NULL here
CREATE UNIQUE INDEX sessions_origin ON sessions(origin);
ALTER TABLE trials ADD COLUMN origin TEXT;
CREATE UNIQUE INDEX trials_origin ON trials(origin);
ALTER TABLE calibrations ADD COLUMN origin TEXT;
CREATE UNIQUE INDEX calibrations_origin ON calibrations(origin);
CREATE INDEX result_frames_time ON result_frames(trial_id, time);  -- review: a range's first frame
CREATE TABLE archive_pushes (
  trial_id INTEGER PRIMARY KEY REFERENCES trials(id) ON DELETE CASCADE,
  archive_trial INTEGER NOT NULL,
  pushed TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')));
)sql",
    nullptr,
};

class SqliteStatement final : public StatementImpl {
 public:
  SqliteStatement(sqlite3* db, std::string_view sql) : db_(db) {
    if (sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr) != SQLITE_OK)
      Throw(db_, "cannot prepare '" + std::string(sql.substr(0, 60)) + "'");
  }
  ~SqliteStatement() override { sqlite3_finalize(stmt_); }

  void Bind(int i, int64_t v) override { Check(sqlite3_bind_int64(stmt_, i, v), i); }
  void Bind(int i, double v) override { Check(sqlite3_bind_double(stmt_, i, v), i); }
  void Bind(int i, std::string_view t) override {
    Check(sqlite3_bind_text(stmt_, i, t.data(), static_cast<int>(t.size()), SQLITE_TRANSIENT), i);
  }
  void BindBlob(int i, const void* data, size_t size) override {
    Check(sqlite3_bind_blob64(stmt_, i, data, size, SQLITE_TRANSIENT), i);
  }
  void BindNull(int i) override { Check(sqlite3_bind_null(stmt_, i), i); }
  bool Step() override {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    Throw(db_, "statement failed");
  }
  void Reset() override {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  int64_t Int(int c) const override { return sqlite3_column_int64(stmt_, c); }
  double Double(int c) const override { return sqlite3_column_double(stmt_, c); }
  std::string Text(int c) const override {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(stmt_, c)) : std::string();
  }
  std::string Blob(int c) const override {
    const void* p = sqlite3_column_blob(stmt_, c);
    return p ? std::string(static_cast<const char*>(p), sqlite3_column_bytes(stmt_, c)) : std::string();
  }
  bool IsNull(int c) const override { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }

 private:
  void Check(int rc, int i) {
    if (rc != SQLITE_OK) Throw(db_, "cannot bind parameter " + std::to_string(i));
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

class SqliteConnection final : public Connection {
 public:
  explicit SqliteConnection(const std::string& path) : path_(path) {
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
    } catch (...) {
      sqlite3_close(db_);
      throw;
    }
  }
  ~SqliteConnection() override { sqlite3_close(db_); }

  std::unique_ptr<StatementImpl> Prepare(std::string_view sql) override {
    return std::make_unique<SqliteStatement>(db_, sql);
  }
  void Exec(std::string_view sql) override {
    char* err = nullptr;
    if (sqlite3_exec(db_, std::string(sql).c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string msg = err ? err : "unknown error";
      sqlite3_free(err);
      throw DatabaseError(path_ + ": " + msg);
    }
  }
  int64_t LastInsertId() override { return sqlite3_last_insert_rowid(db_); }
  int Changes() override { return sqlite3_changes(db_); }
  void Begin() override { Exec("BEGIN IMMEDIATE"); }
  void Commit() override { Exec("COMMIT"); }
  void Rollback() noexcept override { sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr); }
  int SchemaVersion() override {
    SqliteStatement s(db_, "PRAGMA user_version");
    s.Step();
    return static_cast<int>(s.Int(0));
  }
  void Migrate(std::string_view sql, int v) override {
    Exec(sql);
    Exec("PRAGMA user_version = " + std::to_string(v));
  }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

}  // namespace

const char* const* SqliteMigrations() { return kSqliteMigrations; }

std::unique_ptr<Connection> OpenSqlite(const std::string& path) { return std::make_unique<SqliteConnection>(path); }

bool Database::IsPostgres(std::string_view w) {
  return w.rfind("postgresql://", 0) == 0 || w.rfind("postgres://", 0) == 0 ||
         (w.find('=') != std::string_view::npos &&
          (w.find("dbname=") != std::string_view::npos || w.find("host=") != std::string_view::npos ||
           w.find("service=") != std::string_view::npos));
}

Database::Database(const std::string& where) : Database(where, kSchemaVersion) {}

Database::Database(const std::string& where, int target)
    : path_(where), engine_(IsPostgres(where) ? Engine::kPostgres : Engine::kSqlite),
      c_(engine_ == Engine::kPostgres ? OpenPostgres(where) : OpenSqlite(where)) {
  if (schema_version() > kSchemaVersion)
    throw DatabaseError(redacted() + ": schema version " + std::to_string(schema_version()) +
                        " is newer than this server's " + std::to_string(kSchemaVersion));
  Migrate(target);
}

Database::~Database() = default;
Database::Database(Database&&) noexcept = default;

Database Database::OpenAtVersion(const std::string& where, int version) { return Database(where, version); }

int Database::schema_version() { return c_->SchemaVersion(); }

void Database::Migrate(int target) {
  const char* const* m = engine_ == Engine::kPostgres ? PostgresMigrations() : SqliteMigrations();
  // Read inside the transaction: a second server migrating the same database at once waits
  // (SQLite: the write lock; PostgreSQL: an advisory lock) and then finds nothing to do.
  for (int v = schema_version(); v < target; v = schema_version())
    Transaction([&] {
      const int now = schema_version();
      if (now == v) c_->Migrate(m[v], v + 1);
    });
}

void Database::Exec(std::string_view sql) { c_->Exec(sql); }

void Database::Transaction(const std::function<void()>& f) {
  c_->Begin();
  try {
    f();
    c_->Commit();
  } catch (...) {
    c_->Rollback();
    throw;
  }
}

std::string Database::Redact(const std::string& where) {
  if (!IsPostgres(where)) return where;
  std::string s = where;
  // URI: postgresql://user:secret@host → postgresql://user:***@host
  if (const size_t scheme = s.find("://"); scheme != std::string::npos) {
    const size_t at = s.find('@', scheme);
    const size_t colon = s.find(':', scheme + 3);
    if (at != std::string::npos && colon != std::string::npos && colon < at) s.replace(colon + 1, at - colon - 1, "***");
  }
  // key=value: password=secret → password=***
  if (const size_t p = s.find("password="); p != std::string::npos) {
    const size_t end = s.find(' ', p);
    s.replace(p + 9, (end == std::string::npos ? s.size() : end) - p - 9, "***");
  }
  return s;
}

}  // namespace myolive::storage
