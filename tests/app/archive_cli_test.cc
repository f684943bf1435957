// The archive through the CLI (archive issue). The crash test: a lab server (`myolive serve
// --demo` with a database and an archive) is killed with SIGKILL in the middle of a push, 20
// times, then left to finish; the archive (a real PostgreSQL server) ends with every completed
// trial exactly once, each identical to the lab's copy: its row, events and every raw and result
// frame's bytes. Users and roles managed on the archive with `myolive user`; `serve` refusing
// what cannot work.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <random>
#include <thread>

#include "storage/archive.h"
#include "storage/trials.h"
#include "tests/storage/stores.h"
#include "storage/users.h"
#include "tests/app/run_cli.h"
#include "tests/storage/synthetic_trial.h"

namespace myolive {
namespace {

using Clock = std::chrono::steady_clock;

// `myolive serve …` with its standard error on a pipe, read line by line.
class Serve {
 public:
  explicit Serve(const std::vector<std::string>& args) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe");
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 2);
      const int null = open("/dev/null", O_WRONLY);
      dup2(null, 1);
      close(fds[0]);
      std::vector<char*> argv{const_cast<char*>(MYOLIVE_BIN), const_cast<char*>("serve")};
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(MYOLIVE_BIN, argv.data());
      _exit(127);
    }
    close(fds[1]);
    fd_ = fds[0];
  }
  ~Serve() {
    Kill(SIGKILL);
    close(fd_);
  }
  // The next line, or "" when none came within `timeout` (or the process ended).
  std::string Line(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (true) {
      if (const size_t nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string l = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return l;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return "";
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left)) <= 0) return "";
      char b[4096];
      const ssize_t n = read(fd_, b, sizeof b);
      if (n <= 0) return "";
      buffer_.append(b, static_cast<size_t>(n));
    }
  }
  // Waits for a line containing `what`; false after `timeout`.
  bool Await(const std::string& what, std::chrono::milliseconds timeout, std::string* line = nullptr) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      const std::string l = Line(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()));
      if (l.find(what) != std::string::npos) {
        if (line) *line = l;
        return true;
      }
      if (l.empty() && Exited()) return false;
    }
    return false;
  }
  void Kill(int sig) {
    if (pid_ <= 0) return;
    kill(pid_, sig);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = 0;
  }

 private:
  bool Exited() {
    int status = 0;
    return waitpid(pid_, &status, WNOHANG) == pid_ && (pid_ = 0, true);
  }
  pid_t pid_ = 0;
  int fd_ = -1;
  std::string buffer_;
};

std::vector<std::string> Rows(storage::Database& db, const std::string& table, int64_t trial) {
  std::vector<std::string> out;
  storage::Statement s = db.Prepare("SELECT number, time, data FROM " + table + " WHERE trial_id = ? ORDER BY number");
  s.Bind(1, trial);
  while (s.Step()) out.push_back(std::to_string(s.Int(0)) + " " + std::to_string(s.Double(1)) + " " + s.Blob(2));
  return out;
}

TEST(ArchiveKill, TwentySigkillsInTheMiddleOfPushesLeaveEveryTrialExactlyOnce) {
  MYOLIVE_NEED_POSTGRES(pg);
  const std::string archive_at = pg->NewDatabase();
  const std::string lab = testing::TempDb("archive-kill-lab.db");
  std::vector<int64_t> trials;
  int64_t expected = 0;  // frames
  auto record = [&](int count) {  // more completed trials, while no server runs
    for (int i = 0; i < count; ++i) {
      const int frames = 4000 + 100 * static_cast<int>(trials.size() % 14);
      trials.push_back(testing::RecordSyntheticTrial(lab, "walk " + std::to_string(trials.size()), frames));
      expected += frames;
    }
  };
  record(14);
  const std::string config = testing::TempDb("archive-kill.json");
  std::ofstream(config) << "{\"demo\": true, \"database\": \"" << lab << "\", \"archive\": {\"postgres\": \"" << archive_at
                        << "\"}}";
  const std::vector<std::string> args{"--config", config, "--port", "0"};

  // How long one push takes here (the first trial, uninterrupted), to aim the kills inside.
  double push_s = 0;
  {
    Serve s(args);
    std::string done;
    ASSERT_TRUE(s.Await("archive: pushing trial", std::chrono::seconds(60)));
    const auto t0 = Clock::now();
    ASSERT_TRUE(s.Await(" is archive trial ", std::chrono::seconds(60), &done)) << "no push completed";
    push_s = std::chrono::duration<double>(Clock::now() - t0).count();
    s.Kill(SIGKILL);
  }
  std::mt19937 rng(2026);
  std::uniform_int_distribution<int> nth(1, 2);
  std::uniform_real_distribution<double> into(0.05, 0.9);
  int mid_push = 0;
  for (int run = 0; run < 20; ++run) {
    {  // every run has two pushes to make (a fast machine may have finished them all)
      storage::Database l(lab);
      const int pending = static_cast<int>(storage::PendingPushes(l).size());
      if (pending < 3) record(3 - pending);
    }
    Serve s(args);
    // The n-th push of this run, then a kill part-way into it.
    const int n = nth(rng);
    bool started = false;
    for (int k = 0; k < n; ++k) {
      started = s.Await("archive: pushing trial", std::chrono::seconds(60));
      if (!started) break;
    }
    ASSERT_TRUE(started) << "run " << run << ": no push under way (all pushed already?)";
    const auto kill_at = Clock::now() + std::chrono::duration<double>(into(rng) * push_s);
    bool completed = false;
    while (Clock::now() < kill_at) {
      const std::string l = s.Line(std::chrono::duration_cast<std::chrono::milliseconds>(kill_at - Clock::now()));
      if (l.find(" is archive trial ") != std::string::npos) completed = true;
      if (l.find("archive: pushing trial") != std::string::npos) completed = false;  // the next one started
    }
    s.Kill(SIGKILL);
    mid_push += !completed;
  }
  std::cout << "one push " << push_s << " s; " << mid_push << " of 20 kills landed in the middle of a push\n";
  EXPECT_GE(mid_push, 18);
  {
    storage::Database l(lab);
    std::cout << storage::PendingPushes(l).size() << " of " << trials.size() << " trials still pending after the kills\n";
  }
  // Left to finish: every trial pushed, then a clean stop.
  {
    Serve s(args);
    storage::Database l(lab);
    const auto deadline = Clock::now() + std::chrono::seconds(120);
    while (!storage::PendingPushes(l).empty() && Clock::now() < deadline) s.Line(std::chrono::milliseconds(200));
    s.Kill(SIGTERM);
    ASSERT_TRUE(storage::PendingPushes(l).empty());
  }
  storage::Database l(lab), a(archive_at);
  const std::string origin = storage::StoreOrigin(l);
  storage::Statement count = a.Prepare("SELECT count(*), count(DISTINCT origin) FROM trials");
  ASSERT_TRUE(count.Step());
  EXPECT_EQ(count.Int(0), static_cast<int64_t>(trials.size()));
  EXPECT_EQ(count.Int(1), static_cast<int64_t>(trials.size()));
  for (int64_t t : trials) {
    storage::Statement s = a.Prepare("SELECT id FROM trials WHERE origin = ?");
    s.Bind(1, origin + "/t" + std::to_string(t));
    ASSERT_TRUE(s.Step()) << "trial " << t << " is not in the archive";
    const int64_t at = s.Int(0);
    EXPECT_FALSE(s.Step());
    const auto x = storage::GetTrial(l, t), y = storage::GetTrial(a, at);
    EXPECT_EQ(x->name(), y->name());
    EXPECT_EQ(x->frames(), y->frames());
    EXPECT_EQ(x->events_size(), y->events_size());
    for (const char* table : {"raw_frames", "result_frames"}) {
      const auto lr = Rows(l, table, t), ar = Rows(a, table, at);
      EXPECT_EQ(lr.size(), x->frames()) << table;
      EXPECT_TRUE(lr == ar) << "trial " << t << " " << table << ": " << lr.size() << " rows in the lab, " << ar.size()
                            << " in the archive";
    }
  }
  storage::Statement frames = a.Prepare("SELECT count(*) FROM raw_frames");
  frames.Step();
  EXPECT_EQ(frames.Int(0), expected);
}

TEST(ArchiveCli, UsersAndRolesAreManagedOnTheArchiveAndServeRefusesWhatCannotWork) {
  MYOLIVE_NEED_POSTGRES(pg);
  const std::string archive_at = pg->NewDatabase();
  const std::string pw = testing::TempDb("archive-cli-password.txt");
  std::ofstream(pw) << "reviewer-password\n";
  std::string out;
  ASSERT_EQ(testing::RunCli("user add rita --role reviewer --db '" + archive_at + "' < " + pw, &out), 0) << out;
  ASSERT_EQ(testing::RunCli("user list --db '" + archive_at + "'", &out), 0) << out;
  EXPECT_NE(out.find("rita\treviewer"), std::string::npos) << out;
  {
    storage::Database a(archive_at);
    EXPECT_TRUE(storage::CheckPassword(a, "rita", "reviewer-password"));
    storage::Statement s = a.Prepare("SELECT count(*) FROM audit_log WHERE action = 'user_add'");
    s.Step();
    EXPECT_EQ(s.Int(0), 1);  // audited in the archive
  }
  // A lab server's archive needs the lab's database; a review server needs an archive and no source.
  const std::string cfg = testing::TempDb("archive-cli.json");
  std::ofstream(cfg) << "{\"demo\": true, \"archive\": {\"postgres\": \"" << archive_at << "\"}}";
  EXPECT_EQ(testing::RunCli("serve --config " + cfg + " --port 0", &out), 2) << out;
  EXPECT_NE(out.find("give --db"), std::string::npos) << out;
  EXPECT_EQ(testing::RunCli("serve --review --config " + cfg + " --port 0", &out), 2) << out;
  EXPECT_NE(out.find("no camera source"), std::string::npos) << out;
  std::ofstream(cfg) << "{}";
  EXPECT_EQ(testing::RunCli("serve --review --config " + cfg + " --port 0", &out), 2) << out;
  EXPECT_NE(out.find("needs its archive"), std::string::npos) << out;
  std::ofstream(cfg) << "{\"demo\": true, \"database\": \"" << testing::TempDb("x.db") << "\", \"archive\": {\"postgres\": \"/tmp/x.db\"}}";
  EXPECT_EQ(testing::RunCli("serve --config " + cfg + " --port 0", &out), 2) << out;
  EXPECT_NE(out.find("not a PostgreSQL connection string"), std::string::npos) << out;
}

}  // namespace
}  // namespace myolive
