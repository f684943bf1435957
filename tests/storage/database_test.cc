// The store on both engines (SQLite file, PostgreSQL server): migrations from empty and from
// every earlier version, foreign keys, the append-only audit log, users (Argon2id) and tokens,
// bound parameters; SQLite's WAL and integrity. And the PostgreSQL dialect's own parts: `?N`
// parameters, binary results by column type, NaN and infinities, bytea.
#include "storage/database.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "storage/users.h"
#include "tests/storage/stores.h"

namespace myolive::storage {
namespace {

using testing::TempDb;

std::string One(Database& db, const std::string& sql) {
  Statement s = db.Prepare(sql);
  return s.Step() ? s.Text(0) : "";
}

std::string Tables(Database& db) {
  return One(db, db.engine() == Engine::kSqlite
                     ? "SELECT group_concat(name, ' ') FROM (SELECT name FROM sqlite_master WHERE type = 'table' "
                       "AND name != 'sqlite_stat1' ORDER BY name)"
                     : "SELECT string_agg(tablename, ' ' ORDER BY tablename) FROM pg_tables WHERE schemaname = 'public' "
                       "AND tablename != 'myolive_schema'");
}

class Store : public ::testing::TestWithParam<Engine> {};
INSTANTIATE_TEST_SUITE_P(Engines, Store, ::testing::Values(Engine::kSqlite, Engine::kPostgres), testing::EngineName);

TEST_P(Store, MigratesAnEmptyDatabaseToTheCurrentSchema) {
  MYOLIVE_FRESH_STORE(where);
  Database db(where);
  EXPECT_EQ(db.engine(), GetParam());
  EXPECT_EQ(db.schema_version(), Database::kSchemaVersion);
  EXPECT_EQ(Tables(db), "annotations archive_pushes audit_log calibrations events meta raw_frames result_frames "
                        "sessions subjects tokens trials users");
  EXPECT_EQ(One(db, "SELECT length(value) FROM meta WHERE key = 'origin'"), "32");  // the store's identity
  if (GetParam() == Engine::kSqlite) {
    EXPECT_EQ(One(db, "PRAGMA journal_mode"), "wal");
    EXPECT_EQ(One(db, "PRAGMA foreign_keys"), "1");
    EXPECT_EQ(One(db, "PRAGMA integrity_check"), "ok");
  }
}

TEST_P(Store, MigratesFromEveryEarlierVersionKeepingTheData) {
  for (int v = 0; v < Database::kSchemaVersion; ++v) {
    MYOLIVE_FRESH_STORE(where, std::to_string(v));
    {
      Database old = Database::OpenAtVersion(where, v);
      EXPECT_EQ(old.schema_version(), v);
      if (v >= 1) old.Exec("INSERT INTO subjects (code, mass) VALUES ('S01', 61.5)");
    }
    Database db(where);
    EXPECT_EQ(db.schema_version(), Database::kSchemaVersion) << "from " << v;
    if (v >= 1) {
      EXPECT_EQ(One(db, "SELECT mass FROM subjects WHERE code = 'S01'"), "61.5");
    }
    if (GetParam() == Engine::kSqlite) {
      EXPECT_EQ(One(db, "PRAGMA integrity_check"), "ok");
    }
  }
}

TEST_P(Store, RefusesANewerSchemaAndForeignKeyViolations) {
  MYOLIVE_FRESH_STORE(where);
  {
    Database db(where);
    db.Exec(GetParam() == Engine::kSqlite ? "PRAGMA user_version = 99" : "UPDATE myolive_schema SET version = 99");
  }
  EXPECT_THROW(Database db(where), DatabaseError);
  MYOLIVE_FRESH_STORE(fk, "fk");
  Database db(fk);
  EXPECT_THROW(db.Exec("INSERT INTO trials (session_id, name) VALUES (42, 'orphan')"), DatabaseError);
}

TEST_P(Store, TheAuditLogIsAppendOnly) {
  MYOLIVE_FRESH_STORE(where);
  Database db(where);
  Audit(db, "olga", "export", "trial 3 as trc");
  EXPECT_THROW(db.Exec("UPDATE audit_log SET \"user\" = 'mallory'"), DatabaseError);
  EXPECT_THROW(db.Exec("DELETE FROM audit_log"), DatabaseError);
  if (GetParam() == Engine::kPostgres) {
    EXPECT_THROW(db.Exec("TRUNCATE audit_log"), DatabaseError);
  }
  EXPECT_EQ(One(db, "SELECT \"user\" || ' ' || action || ' ' || detail FROM audit_log"), "olga export trial 3 as trc");
}

TEST_P(Store, ParametersAndColumnsKeepTheirValues) {
  MYOLIVE_FRESH_STORE(where);
  Database db(where);
  db.Exec("CREATE TABLE kinds (i BIGINT, d DOUBLE PRECISION, t TEXT, b BYTEA)");
  const std::string blob("\0\x01\xff'\\x?", 7);
  Statement ins = db.Prepare("INSERT INTO kinds (i, d, t, b) VALUES (?, ?, ?, ?)");
  ins.Bind(1, int64_t{-9007199254740993}).Bind(2, 0.1).Bind(3, std::string_view("it's ?1 '?'"))
      .BindBlob(4, blob.data(), blob.size()).Step();
  ins.Reset();
  ins.Bind(1, int64_t{7}).Bind(2, -INFINITY).BindNull(3).BindBlob(4, "", 0).Step();
  EXPECT_EQ(db.Changes(), 1);
  // ?1 twice, a question mark in a literal that is not a parameter, integer and real columns
  // computed by the engine.
  Statement q = db.Prepare(
      "SELECT i, d, t, b, i * 2, count(*) OVER (), t IS NULL FROM kinds "
      "WHERE (i < ?1 OR i = ?1) AND coalesce(t, '') != 'a?b' ORDER BY i");
  q.Bind(1, int64_t{7});
  ASSERT_TRUE(q.Step());
  EXPECT_EQ(q.Int(0), -9007199254740993);
  EXPECT_EQ(q.Double(1), 0.1);
  EXPECT_EQ(q.Text(2), "it's ?1 '?'");
  EXPECT_EQ(q.Blob(3), blob);
  EXPECT_EQ(q.Text(4), "-18014398509481986");
  EXPECT_EQ(q.Int(5), 2);
  EXPECT_EQ(q.Int(6), 0);
  ASSERT_TRUE(q.Step());
  EXPECT_EQ(q.Int(0), 7);
  EXPECT_EQ(q.Double(1), -INFINITY);
  EXPECT_TRUE(q.IsNull(2));
  EXPECT_EQ(q.Blob(3), "");
  EXPECT_EQ(q.Int(6), 1);
  EXPECT_FALSE(q.Step());
  // A failed statement leaves a clear error and the connection usable.
  EXPECT_THROW(db.Exec("SELECT * FROM no_such_table"), DatabaseError);
  EXPECT_THROW(db.Transaction([&] {
    db.Exec("INSERT INTO kinds (i) VALUES (1)");
    throw DatabaseError("abandoned");
  }), DatabaseError);
  EXPECT_EQ(One(db, "SELECT count(*) FROM kinds"), "2");  // rolled back
}

TEST(Postgres, NotANumberAndAWrongAddressAreClear) {
  MYOLIVE_NEED_POSTGRES(pg);
  Database db(pg->NewDatabase());
  Statement s = db.Prepare("SELECT CAST(? AS DOUBLE PRECISION), CAST(? AS DOUBLE PRECISION)");
  s.Bind(1, double(NAN)).Bind(2, 1e308).Step();
  EXPECT_TRUE(std::isnan(s.Double(0)));
  EXPECT_EQ(s.Double(1), 1e308);
  try {
    Database bad(pg->Connection("no_such_database") + " password=secret");
    FAIL() << "opened a database that does not exist";
  } catch (const DatabaseError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot connect to the PostgreSQL archive"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(Database::IsPostgres("postgresql://u:p@h/db"));
  EXPECT_TRUE(Database::IsPostgres("host=/tmp dbname=a"));
  EXPECT_FALSE(Database::IsPostgres("/var/lib/myolive/lab.db"));
  EXPECT_FALSE(Database::IsPostgres(":memory:"));
}

TEST(Postgres, RedactsPasswordsFromTheAddress) {
  EXPECT_EQ(Database::Redact("postgresql://olga:secret@archive.example/myolive"),
            "postgresql://olga:***@archive.example/myolive");
  EXPECT_EQ(Database::Redact("host=db password=secret dbname=a"), "host=db password=*** dbname=a");
  EXPECT_EQ(Database::Redact("postgresql://archive.example:5433/myolive"), "postgresql://archive.example:5433/myolive");
  EXPECT_EQ(Database::Redact("/data/lab.db"), "/data/lab.db");
}

TEST_P(Store, PasswordsAreArgon2idHashesAndTokensExpireAndRevoke) {
  MYOLIVE_FRESH_STORE(where);
  Database db(where);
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

TEST_P(Store, InjectionAttemptsAreData) {
  MYOLIVE_FRESH_STORE(where);
  Database db(where);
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
