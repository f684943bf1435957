// SQLite storage (storage issue): one database file per server, opened with WAL journaling and
// foreign keys, migrated at start-up to the current schema (PRAGMA user_version). Statements
// bind every parameter; SQL text is never assembled from input.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace myolive::storage {

class DatabaseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(Statement&& o) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Parameters are 1-based, as in SQLite.
  Statement& Bind(int i, int64_t v);
  Statement& Bind(int i, double v);
  Statement& Bind(int i, std::string_view text);
  Statement& BindBlob(int i, const void* data, size_t size);
  Statement& BindNull(int i);
  // Next row: true while there is one; throws on errors.
  bool Step();
  void Reset();  // for re-use: clears bindings too
  // Columns are 0-based.
  int64_t Int(int col) const;
  double Double(int col) const;
  std::string Text(int col) const;
  std::string Blob(int col) const;
  bool IsNull(int col) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

class Database {
 public:
  // Opens (creating) `path` (":memory:" for a private in-memory database) and migrates it.
  explicit Database(const std::string& path);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  static constexpr int kSchemaVersion = 3;
  int schema_version();
  // Applies the migrations from the file's version up to `target` (tests: every earlier version).
  void Migrate(int target = kSchemaVersion);

  Statement Prepare(std::string_view sql) { return Statement(db_, sql); }
  void Exec(std::string_view sql);  // statements without parameters (schema, pragmas)
  int64_t LastInsertId() const;
  int Changes() const;
  // Runs f inside BEGIN IMMEDIATE … COMMIT; rolls back and rethrows if f throws.
  void Transaction(const std::function<void()>& f);
  const std::string& path() const { return path_; }

  // The schema at `version` exactly, for migration tests.
  static Database OpenAtVersion(const std::string& path, int version);

 private:
  Database(const std::string& path, int target);
  std::string path_;
  sqlite3* db_ = nullptr;
};

}  // namespace myolive::storage
