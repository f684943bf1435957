// The SQLite store: migrations from an empty file and from every earlier version, WAL and
// foreign keys, the append-only audit log, users (Argon2id) and tokens, bound parameters.
#include "storage/database.h"

#include <gtest/gtest.h>

#include "tests/storage/temp_db.h"

#include <cstdio>

#include "storage/users.h"

namespace myolive::storage {
namespace {

using testing::TempDb;

std::string One(Database& db, const std::string& sql) {
  Statement s = db.Prepare(sql);
  return s.Step() ? s.Text(0) : "";
}

std::string Tables(Database& db) {
  return One(db, "SELECT group_concat(name, ' ') FROM (SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name)");
}

TEST(Database, MigratesAnEmptyFileToTheCurrentSchema) {
  const std::string f = TempDb("empty.db");
  Database db(f);
  EXPECT_EQ(db.schema_version(), Database::kSchemaVersion);
  EXPECT_EQ(Tables(db), "annotations audit_log calibrations events raw_frames result_frames sessions subjects tokens trials users");
  EXPECT_EQ(One(db, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(One(db, "PRAGMA foreign_keys"), "1");
  EXPECT_EQ(One(db, "PRAGMA integrity_check"), "ok");
}

TEST(Database, MigratesFromEveryEarlierVersionKeepingTheData) {
  for (int v = 0; v < Database::kSchemaVersion; ++v) {
    const std::string f = TempDb("old.db");
    {
      Database old = Database::OpenAtVersion(f, v);
      EXPECT_EQ(old.schema_version(), v);
      if (v >= 1) old.Exec("INSERT INTO subjects (code, mass) VALUES ('S01', 61.5)");
    }
    Database db(f);
    EXPECT_EQ(db.schema_version(), Database::kSchemaVersion) << "from " << v;
    if (v >= 1) {
      EXPECT_EQ(One(db, "SELECT mass FROM subjects WHERE code = 'S01'"), "61.5");
    }
    EXPECT_EQ(One(db, "PRAGMA integrity_check"), "ok");
  }
}

TEST(Database, RefusesANewerSchemaAndForeignKeyViolations) {
  const std::string f = TempDb("newer.db");
  { Database db(f); db.Exec("PRAGMA user_version = 99"); }
  EXPECT_THROW(Database db(f), DatabaseError);
  Database db(TempDb("fk.db"));
  EXPECT_THROW(db.Exec("INSERT INTO trials (session_id, name) VALUES (42, 'orphan')"), DatabaseError);
}

TEST(Database, TheAuditLogIsAppendOnly) {
  Database db(TempDb("audit.db"));
  Audit(db, "olga", "export", "trial 3 as trc");
  EXPECT_THROW(db.Exec("UPDATE audit_log SET user = 'mallory'"), DatabaseError);
  EXPECT_THROW(db.Exec("DELETE FROM audit_log"), DatabaseError);
  EXPECT_EQ(One(db, "SELECT user || ' ' || action || ' ' || detail FROM audit_log"), "olga export trial 3 as trc");
}

TEST(Users, PasswordsAreArgon2idHashesAndTokensExpireAndRevoke) {
  Database db(TempDb("users.db"));
  const User u = AddUser(db, "olga", Role::kOperator, "correct horse");
  EXPECT_EQ(One(db, "SELECT substr(password_hash, 1, 10) FROM users"), "$argon2id$");
  EXPECT_TRUE(CheckPassword(db, "olga", "correct horse"));
  EXPECT_FALSE(CheckPassword(db, "olga", "Correct horse"));
  EXPECT_FALSE(CheckPassword(db, "nobody", "correct horse"));
  EXPECT_THROW(AddUser(db, "olga", Role::kAdmin, "another password"), DatabaseError);
  EXPECT_THROW(AddUser(db, "short", Role::kAdmin, "1234567"), std::invalid_argument);
  const std::string t = IssueToken(db, u, TokenKind::kApi, 60, "script");
  EXPECT_EQ(t.size(), 64u);
  EXPECT_EQ(UserForToken(db, t)->name, "olga");
  EXPECT_EQ(One(db, "SELECT count(*) FROM tokens WHERE hash = '" + t + "'"), "0");  // only its hash
  RevokeToken(db, t);
  EXPECT_FALSE(UserForToken(db, t));
  EXPECT_FALSE(UserForToken(db, IssueToken(db, u, TokenKind::kSession, -1)));
  EXPECT_TRUE(RemoveUser(db, "olga"));
  EXPECT_FALSE(RemoveUser(db, "olga"));
}

TEST(Users, InjectionAttemptsAreData) {
  Database db(TempDb("inject.db"));
  const std::string before = Tables(db);
  for (const char* name : {"x'); DROP TABLE users; --", "' OR '1'='1", "robert\"; DELETE FROM tokens;"}) {
    AddUser(db, name, Role::kReviewer, "password123");
    EXPECT_TRUE(CheckPassword(db, name, "password123")) << name;
    EXPECT_FALSE(CheckPassword(db, "' OR '1'='1' --", "anything")) << name;
  }
  EXPECT_EQ(Tables(db), before);
  EXPECT_EQ(ListUsers(db).size(), 3u);
}

}  // namespace
}  // namespace myolive::storage
