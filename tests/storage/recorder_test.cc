// The recorder: frames reach the database in batches, a memory budget turns overflow into an
// explicit gap event, and SIGKILL at random moments never corrupts the file nor loses a
// committed batch.
#include "storage/recorder.h"

#include <gtest/gtest.h>

#include "tests/storage/stores.h"
#include "tests/wait_until.h"
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <random>
#include <thread>

#include "storage/trials.h"

namespace myolive::storage {
namespace {

using testing::TempDb;

// A frame as the pipeline hands it over: raw points and a result message — of the frame `lag`
// before (the EKF-D's smoother), none for the first `lag`.
void PushFrame(Recorder* r, uint64_t n, uint64_t lag = 0) {
  v1::RawFrame raw;
  raw.set_number(n);
  raw.set_time(0.01 * n);
  for (int i = 0; i < 108; ++i) raw.add_points(0.001f * i + n);
  if (n < lag) {
    r->Push(raw, nullptr);
    return;
  }
  v1::ServerMessage m;
  v1::Frame* f = m.mutable_frame();
  f->set_number(n - lag);
  f->set_time(0.01 * (n - lag));
  for (int i = 0; i < 52; ++i) f->add_coordinates(0.01f * i), f->add_efforts(i);
  for (int i = 0; i < 54; ++i) f->add_body_positions(1);  // left out when stored
  r->Push(raw, std::make_shared<const std::string>(m.SerializeAsString()));
}

std::string One(Database& db, const std::string& sql) {
  Statement s = db.Prepare(sql);
  return s.Step() ? s.Text(0) : "";
}

class RecorderOn : public ::testing::TestWithParam<Engine> {};
INSTANTIATE_TEST_SUITE_P(Engines, RecorderOn, ::testing::Values(Engine::kSqlite, Engine::kPostgres), testing::EngineName);

TEST_P(RecorderOn, RecordsEveryFrameCompactlyAndClosesTheTrial) {
  MYOLIVE_FRESH_STORE(f);
  int64_t trial = 0;
  {
    Recorder r(f);
    EXPECT_FALSE(r.recording());
    PushFrame(&r, 0);  // idle: ignored
    trial = r.Start({"walk 1", "", "olga", 100, "ekf-k", "{}", ""});
    EXPECT_THROW(r.Start({"again"}), DatabaseError);
    for (uint64_t n = 0; n < 250; ++n) PushFrame(&r, n);
    r.Stop("{\"scaleFactors\":[1.1]}");
    EXPECT_EQ(r.stats().committed, 250u);
    EXPECT_EQ(r.stats().dropped, 0u);
  }
  Database db(f);
  const auto t = GetTrial(db, trial);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->frames(), 250u);
  EXPECT_DOUBLE_EQ(t->started(), 0.0);
  EXPECT_DOUBLE_EQ(t->ended(), 2.49);
  EXPECT_EQ(t->settings(), "{\"scaleFactors\":[1.1]}");
  const auto frames = ReadResultFrames(db, trial, 1.0, 1.5);
  ASSERT_EQ(frames.size(), 51u);
  EXPECT_EQ(frames.front().number(), 100u);
  EXPECT_EQ(frames.front().coordinates_size(), 52);
  EXPECT_EQ(frames.front().body_positions_size(), 0);  // recomputed from z on review
  EXPECT_EQ(ReadRawFrames(db, trial, 1.0, 1.0).at(0).points(5), 0.005f + 100);
}

// The EKF-D's smoother reports a frame two frames after its raw one: each result is stored under
// its own number and time, the raw frames under theirs.
TEST_P(RecorderOn, AResultFrameLaterThanItsRawOneIsStoredUnderItsOwnNumber) {
  MYOLIVE_FRESH_STORE(f);
  int64_t trial = 0;
  {
    Recorder r(f);
    trial = r.Start({"walk 1", "", "olga", 100, "ekf-d", "{}", ""});
    for (uint64_t n = 0; n < 50; ++n) PushFrame(&r, n, 2);
    r.Stop();
  }
  Database db(f);
  const auto results = ReadResultFrames(db, trial, -1e300, 1e300);
  const auto raw = ReadRawFrames(db, trial, -1e300, 1e300);
  ASSERT_EQ(results.size(), 48u);
  ASSERT_EQ(raw.size(), 50u);
  for (size_t i = 0; i < results.size(); ++i) {
    EXPECT_EQ(results[i].number(), i);
    EXPECT_DOUBLE_EQ(results[i].time(), 0.01 * i);
  }
  EXPECT_EQ(raw.back().number(), 49u);
}

TEST(Recorder, ActivationsArePackedToSixteenBitsAndReadBackWithin1e5) {
  v1::Frame f;
  for (int i = 0; i < 86; ++i) f.add_muscle_activations(static_cast<float>(i) / 85.0f * 0.999f + 0.0003f);
  const v1::Frame original = f;
  CompactForStorage(&f);
  EXPECT_EQ(f.muscle_activations_size(), 0);
  EXPECT_EQ(f.muscle_activations_u16().size(), 172u);
  const size_t packed = f.ByteSizeLong();
  ExpandFromStorage(&f);
  ASSERT_EQ(f.muscle_activations_size(), 86);
  for (int i = 0; i < 86; ++i) EXPECT_NEAR(f.muscle_activations(i), original.muscle_activations(i), 0.5 / 65535 + 1e-7);
  EXPECT_LT(packed, original.ByteSizeLong() - 160);
  // Outside [0, 1] (not an activation the optimizer gives): kept as floats, exactly.
  v1::Frame odd;
  odd.add_muscle_activations(1.25f);
  CompactForStorage(&odd);
  EXPECT_TRUE(odd.muscle_activations_u16().empty());
  EXPECT_EQ(odd.muscle_activations(0), 1.25f);
}

TEST(Recorder, OverflowBeyondTheBudgetIsAnExplicitGap) {
  const std::string f = TempDb("gap.db");
  int64_t trial = 0;
  {
    Recorder r(f, /*memory_budget=*/20000, /*batch_ms=*/300);
    trial = r.Start({"fast"});
    for (uint64_t n = 0; n < 200; ++n) PushFrame(&r, n);  // far beyond 20 kB before a batch
    // The kept frames committed (the budget free again), then one more frame after the gap.
    ASSERT_TRUE(myolive::testing::WaitUntil([&] { return r.stats().committed + r.stats().dropped >= 200; },
                                            std::chrono::seconds(10)));
    PushFrame(&r, 200);
    r.Stop();
    EXPECT_GT(r.stats().dropped, 100u);
  }
  Database db(f);
  const auto t = GetTrial(db, trial);
  ASSERT_TRUE(t);
  ASSERT_EQ(t->events_size(), 1);
  EXPECT_EQ(t->events(0).kind(), "gap");
  EXPECT_NE(t->events(0).message().find("were not recorded"), std::string::npos) << t->events(0).message();
  EXPECT_EQ(t->frames() + std::stoul(t->events(0).message()), 201u);  // every frame accounted for
}

TEST(Recorder, SurvivesSigkillAtRandomMomentsWithEveryCommittedBatch) {
  const std::string f = TempDb("kill.db");
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> wait_ms(30, 400);
  uint64_t total = 0;
  for (int run = 0; run < 24; ++run) {
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {  // record at 1 kHz, reporting every commit
      close(fds[0]);
      Recorder r(f, size_t(64) << 20, 20);
      r.Start({"run " + std::to_string(run)});
      uint64_t reported = 0;
      for (uint64_t n = 0;; ++n) {
        PushFrame(&r, n);
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        const uint64_t c = r.stats().committed;
        if (c != reported && write(fds[1], &c, sizeof c) == sizeof c) reported = c;
      }
    }
    close(fds[1]);
    std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms(rng)));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    uint64_t committed = 0, c;
    while (read(fds[0], &c, sizeof c) == sizeof c) committed = c;
    close(fds[0]);
    Database db(f);  // opens clean (WAL recovery)
    EXPECT_EQ(One(db, "PRAGMA integrity_check"), "ok") << "run " << run;
    Statement s = db.Prepare(
        "SELECT count(*), coalesce(max(number), -1) FROM result_frames WHERE trial_id = (SELECT max(id) FROM trials)");
    ASSERT_TRUE(s.Step());
    const uint64_t n = static_cast<uint64_t>(s.Int(0));
    EXPECT_GE(n, committed) << "run " << run << ": a committed batch was lost";
    EXPECT_EQ(s.Int(1), static_cast<int64_t>(n) - 1) << "run " << run << ": frames missing in between";
    total += n;
  }
  std::cout << "24 kills; " << total << " frames survived in all\n";
}

}  // namespace
}  // namespace myolive::storage
