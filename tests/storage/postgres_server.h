// A real PostgreSQL server for the tests (archive issue): started on first use in a fresh
// temporary directory (initdb, pg_ctl; listening on a Unix socket there only, no TCP), stopped
// and removed when the test process ends. Each caller gets a database of its own.
// Debian's server binaries live in /usr/lib/postgresql/N/bin; as root the server runs as the
// `postgres` user (initdb refuses root). Without them: an empty string (the caller skips, or
// fails where CI=true).
#pragma once

#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace myolive::testing {

class PostgresServer {
 public:
  // The shared server of this process, or nullptr where PostgreSQL's binaries are missing.
  static PostgresServer* Get() {
    static PostgresServer* server = [] () -> PostgresServer* {
      const std::string bin = FindBin();
      if (bin.empty()) return nullptr;
      static PostgresServer s(bin);
      return &s;
    }();
    return server;
  }
  // Why Get() is null, for the skip message.
  static const char* missing() { return "PostgreSQL's server (initdb, pg_ctl) is not installed: deploy/setup.sh --tests"; }

  // A new, empty database on this server; its connection string.
  std::string NewDatabase(const std::string& prefix = "t") {
    const std::string name = prefix + std::to_string(getpid()) + "_" + std::to_string(++count_);
    Run(bin_ + "/psql -q -h " + dir_ + " -U myolive -d postgres -c 'CREATE DATABASE " + name + "'");
    return Connection(name);
  }
  std::string Connection(const std::string& db) const { return "host=" + dir_ + " user=myolive dbname=" + db; }
  const std::string& dir() const { return dir_; }

  // For tests of a lost connection.
  void Stop() { Run(As() + bin_ + "/pg_ctl -D " + dir_ + "/data -m fast -w stop >/dev/null"); }
  void Start() {
    Run(As() + bin_ + "/pg_ctl -D " + dir_ + "/data -l " + dir_ + "/log -w -o \"-k " + dir_ +
        " -c listen_addresses='' -F\" start >/dev/null");
  }

  ~PostgresServer() {
    std::system((As() + bin_ + "/pg_ctl -D " + dir_ + "/data -m immediate -w stop >/dev/null 2>&1").c_str());
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

 private:
  explicit PostgresServer(std::string bin) : bin_(std::move(bin)) {
    std::string templ = std::filesystem::temp_directory_path().string() + "/myolive-pg-XXXXXX";
    if (!mkdtemp(templ.data())) throw std::runtime_error("cannot make a temporary directory for PostgreSQL");
    dir_ = templ;
    chmod(dir_.c_str(), 0755);
    if (geteuid() == 0) {
      const passwd* pw = getpwnam("postgres");
      if (!pw) throw std::runtime_error("running as root and there is no 'postgres' user to run the server as");
      if (chown(dir_.c_str(), pw->pw_uid, pw->pw_gid) != 0) throw std::runtime_error("cannot chown " + dir_);
    }
    Run(As() + bin_ + "/initdb -D " + dir_ + "/data -A trust -U myolive --no-sync -E UTF8 --locale=C >" + dir_ +
        "/initdb.log 2>&1");
    Start();
  }
  static std::string FindBin() {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator("/usr/lib/postgresql", ec))
      if (std::filesystem::exists(e.path() / "bin" / "initdb")) return (e.path() / "bin").string();
    return "";
  }
  std::string As() const { return geteuid() == 0 ? "runuser -u postgres -- " : ""; }
  void Run(const std::string& cmd) const {
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error("PostgreSQL test server: failed: " + cmd);
  }
  std::string bin_, dir_;
  int count_ = 0;
};

}  // namespace myolive::testing
