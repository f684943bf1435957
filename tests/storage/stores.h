// The engines the storage tests run against (archive issue): each parametrised test runs on a
// fresh SQLite file and on a fresh database of a real PostgreSQL server (postgres_server.h).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "storage/database.h"
#include "tests/storage/postgres_server.h"
#include "tests/storage/temp_db.h"

namespace myolive::testing {

inline std::string EngineName(const ::testing::TestParamInfo<storage::Engine>& p) {
  return p.param == storage::Engine::kSqlite ? "Sqlite" : "Postgres";
}

// A fresh store of `engine`, named after the running test; empty where PostgreSQL is missing.
inline std::string FreshStore(storage::Engine engine, const std::string& tag = "") {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "_" + info->name() + tag;
  for (char& c : name)
    if (!isalnum(static_cast<unsigned char>(c))) c = '_';
  if (engine == storage::Engine::kSqlite) return TempDb(name + ".db");
  PostgresServer* pg = PostgresServer::Get();
  return pg ? pg->NewDatabase() : "";
}

inline bool InCi() {
  const char* ci = std::getenv("CI");
  return ci && std::strcmp(ci, "true") == 0;
}

}  // namespace myolive::testing

// Declares `pg`, the test's PostgreSQL server; skips (fails where CI=true) without one.
#define MYOLIVE_NEED_POSTGRES(pg)                                                           \
  ::myolive::testing::PostgresServer* pg = ::myolive::testing::PostgresServer::Get();       \
  if (!pg) {                                                                                \
    if (::myolive::testing::InCi()) FAIL() << ::myolive::testing::PostgresServer::missing(); \
    GTEST_SKIP() << ::myolive::testing::PostgresServer::missing();                          \
  }

// Declares `var`, a fresh store of the test's engine parameter; skips (fails where CI=true)
// when PostgreSQL is not installed.
#define MYOLIVE_FRESH_STORE(var, ...)                                                    \
  const std::string var = ::myolive::testing::FreshStore(GetParam(), ##__VA_ARGS__);      \
  if (var.empty()) {                                                                     \
    if (::myolive::testing::InCi()) FAIL() << ::myolive::testing::PostgresServer::missing(); \
    GTEST_SKIP() << ::myolive::testing::PostgresServer::missing();                        \
  }
