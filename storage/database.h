// The store (storage issue, archive issue): one interface, two engines. A `Database` is a
// connection to either a SQLite file (one per lab server, WAL journaling, foreign keys) or a
// PostgreSQL database (the archive many labs push to and review servers read), chosen by the
// address it is opened with. Both are migrated at start-up to the same schema, written once per
// engine's dialect; the queries of trials.cc, users.cc, export.cc, the recorder and the
// reprocessing are one text for both, in the subset of SQL the two share, with `?` or `?N`
// parameters. Statements bind every parameter; SQL text is never assembled from input.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

namespace myolive::storage {

class DatabaseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One engine's prepared statement.
class StatementImpl {
 public:
  virtual ~StatementImpl() = default;
  virtual void Bind(int i, int64_t v) = 0;
  virtual void Bind(int i, double v) = 0;
  virtual void Bind(int i, std::string_view text) = 0;
  virtual void BindBlob(int i, const void* data, size_t size) = 0;
  virtual void BindNull(int i) = 0;
  virtual bool Step() = 0;
  virtual void Reset() = 0;
  virtual int64_t Int(int col) const = 0;
  virtual double Double(int col) const = 0;
  virtual std::string Text(int col) const = 0;
  virtual std::string Blob(int col) const = 0;
  virtual bool IsNull(int col) const = 0;
};

class Statement {
 public:
  explicit Statement(std::unique_ptr<StatementImpl> impl) : impl_(std::move(impl)) {}

  // Parameters are 1-based, as in SQLite.
  Statement& Bind(int i, int64_t v) { return impl_->Bind(i, v), *this; }
  Statement& Bind(int i, double v) { return impl_->Bind(i, v), *this; }
  Statement& Bind(int i, std::string_view text) { return impl_->Bind(i, text), *this; }
  Statement& BindBlob(int i, const void* data, size_t size) { return impl_->BindBlob(i, data, size), *this; }
  Statement& BindNull(int i) { return impl_->BindNull(i), *this; }
  // Next row: true while there is one; throws on errors.
  bool Step() { return impl_->Step(); }
  void Reset() { impl_->Reset(); }  // for re-use: clears bindings too
  // Columns are 0-based.
  int64_t Int(int col) const { return impl_->Int(col); }
  double Double(int col) const { return impl_->Double(col); }
  std::string Text(int col) const { return impl_->Text(col); }
  std::string Blob(int col) const { return impl_->Blob(col); }
  bool IsNull(int col) const { return impl_->IsNull(col); }

 private:
  std::unique_ptr<StatementImpl> impl_;
};

enum class Engine { kSqlite, kPostgres };

// One engine's connection.
class Connection {
 public:
  virtual ~Connection() = default;
  virtual std::unique_ptr<StatementImpl> Prepare(std::string_view sql) = 0;
  virtual void Exec(std::string_view sql) = 0;
  virtual int64_t LastInsertId() = 0;
  virtual int Changes() = 0;
  virtual void Begin() = 0;  // a write transaction (SQLite: BEGIN IMMEDIATE)
  virtual void Commit() = 0;
  virtual void Rollback() noexcept = 0;
  virtual int SchemaVersion() = 0;
  // Applies migration `sql` (inside the transaction Begin opened) and records version `v`.
  virtual void Migrate(std::string_view sql, int v) = 0;
};

class Database {
 public:
  // `where`: a SQLite file (created if missing; ":memory:" for a private in-memory database)
  // or a PostgreSQL connection string ("postgresql://…", "postgres://…" or key=value pairs
  // such as "host=/run/pg dbname=archive"). Migrates to the current schema.
  explicit Database(const std::string& where);
  ~Database();
  Database(Database&&) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  static constexpr int kSchemaVersion = 4;
  static bool IsPostgres(std::string_view where);
  Engine engine() const { return engine_; }
  int schema_version();
  // Applies the migrations from the database's version up to `target` (tests: every earlier
  // version).
  void Migrate(int target = kSchemaVersion);

  Statement Prepare(std::string_view sql) { return Statement(c_->Prepare(sql)); }
  void Exec(std::string_view sql);  // statements without parameters (schema, pragmas)
  int64_t LastInsertId() { return c_->LastInsertId(); }
  int Changes() { return c_->Changes(); }
  // Runs f inside a write transaction; rolls back and rethrows if f throws.
  void Transaction(const std::function<void()>& f);
  // The address it was opened with (for further connections to the same database).
  const std::string& path() const { return path_; }
  // The address without its password, for logs and the status.
  std::string redacted() const { return Redact(path_); }
  static std::string Redact(const std::string& where);

  // The schema at `version` exactly, for migration tests.
  static Database OpenAtVersion(const std::string& where, int version);

 private:
  Database(const std::string& where, int target);
  std::string path_;
  Engine engine_;
  std::unique_ptr<Connection> c_;
};

// The engines (database.cc, postgres.cc).
std::unique_ptr<Connection> OpenSqlite(const std::string& path);
std::unique_ptr<Connection> OpenPostgres(const std::string& conninfo);
// The migrations of each dialect: entry i takes the schema from version i to i + 1.
const char* const* SqliteMigrations();
const char* const* PostgresMigrations();

}  // namespace myolive::storage
