// Pushing completed trials to the archive (a real PostgreSQL server): every row and frame
// identical to the lab's, a trial pushed twice stored once, an abandoned push leaves nothing,
// two labs share subjects by code, and the background pusher waits out a lost archive.
#include "storage/archive.h"

#include <gtest/gtest.h>

#include "storage/recorder.h"
#include "storage/trials.h"
#include "storage/users.h"
#include "tests/storage/stores.h"
#include "tests/storage/synthetic_trial.h"
#include "tests/wait_until.h"

namespace myolive::storage {
namespace {

using namespace std::chrono_literals;

using testing::RecordSyntheticTrial;

std::vector<std::string> Rows(Database& db, const std::string& table, int64_t trial) {
  std::vector<std::string> out;
  Statement s = db.Prepare("SELECT number, time, data FROM " + table + " WHERE trial_id = ? ORDER BY number");
  s.Bind(1, trial);
  while (s.Step()) out.push_back(std::to_string(s.Int(0)) + " " + std::to_string(s.Double(1)) + " " + s.Blob(2));
  return out;
}

int64_t Count(Database& db, const std::string& sql) {
  Statement s = db.Prepare(sql);
  s.Step();
  return s.Int(0);
}

// The lab's trial and the archive's copy agree in every field, event and frame.
void ExpectSame(Database& lab, int64_t lt, Database& archive, int64_t at) {
  auto a = GetTrial(lab, lt), b = GetTrial(archive, at);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->name(), b->name());
  EXPECT_EQ(a->subject_code(), b->subject_code());
  EXPECT_EQ(a->frames(), b->frames());
  EXPECT_EQ(a->started(), b->started());
  EXPECT_EQ(a->ended(), b->ended());
  EXPECT_EQ(a->camera_rate(), b->camera_rate());
  EXPECT_EQ(a->settings(), b->settings());
  EXPECT_EQ(a->created(), b->created());
  ASSERT_EQ(a->events_size(), b->events_size());
  for (int i = 0; i < a->events_size(); ++i) EXPECT_EQ(a->events(i).message(), b->events(i).message());
  for (const char* table : {"raw_frames", "result_frames"}) {
    const auto x = Rows(lab, table, lt), y = Rows(archive, table, at);
    EXPECT_EQ(x.size(), a->frames());
    EXPECT_TRUE(x == y) << table << ": " << x.size() << " rows in the lab, " << y.size() << " in the archive";
  }
}

TEST(Archive, PushesATrialWhole_OnceHoweverOften) {
  MYOLIVE_NEED_POSTGRES(pg);
  const std::string lab_file = testing::TempDb("archive-lab.db");
  {
    Database lab(lab_file);
    AddSubject(lab, [] { v1::SubjectRecord r; r.set_code("S07"); r.set_mass(61); return r; }());
    v1::Subject c;
    c.set_model("m"), c.add_scale_factors(1.04);
    StoreCalibration(lab, "S07", c);
  }
  const int64_t t1 = RecordSyntheticTrial(lab_file, "walk 1", 640, "S07"), t2 = RecordSyntheticTrial(lab_file, "static", 30);
  Database lab(lab_file);
  lab.Exec("INSERT INTO annotations (trial_id, time, text, author) VALUES (" + std::to_string(t1) + ", 1.5, 'limps', 'rita')");
  lab.Exec("INSERT INTO events (trial_id, time, kind, message) VALUES (" + std::to_string(t1) + ", 0.3, 'mark', 'here')");
  EXPECT_EQ(PendingPushes(lab), (std::vector<int64_t>{t1, t2}));
  Database archive(pg->NewDatabase());
  const int64_t a1 = PushTrial(lab, archive, t1), a2 = PushTrial(lab, archive, t2);
  EXPECT_TRUE(PendingPushes(lab).empty());
  ExpectSame(lab, t1, archive, a1);
  ExpectSame(lab, t2, archive, a2);
  EXPECT_EQ(LatestCalibration(archive, "S07")->scale_factors(0), 1.04);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM annotations WHERE text = 'limps'"), 1);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM trials WHERE origin LIKE '" + StoreOrigin(lab) + "/t%'"), 2);
  // The lab crashed after the archive's commit, before noting it: the next push only notes it.
  lab.Exec("DELETE FROM archive_pushes");
  EXPECT_EQ(PendingPushes(lab).size(), 2u);
  EXPECT_EQ(PushTrial(lab, archive, t1), a1);
  EXPECT_EQ(PushTrial(lab, archive, t2), a2);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM trials"), 2);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM result_frames"), 640 + 30);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM calibrations"), 1);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM sessions"), 2);
}

TEST(Archive, AnAbandonedPushLeavesNothingAndARecordingInProgressWaits) {
  MYOLIVE_NEED_POSTGRES(pg);
  const std::string lab_file = testing::TempDb("archive-abandon.db");
  const int64_t t = RecordSyntheticTrial(lab_file, "walk", 2500);
  Database lab(lab_file), archive(pg->NewDatabase());
  const std::atomic<bool> stop{true};
  EXPECT_THROW(PushTrial(lab, archive, t, &stop), DatabaseError);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM trials"), 0);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM raw_frames"), 0);
  EXPECT_EQ(PendingPushes(lab).size(), 1u);
  Recorder r(lab_file);
  const int64_t open = r.Start({"in progress"});
  EXPECT_EQ(PendingPushes(lab), std::vector<int64_t>{t});  // not while recording
  EXPECT_THROW(PushTrial(lab, archive, open), DatabaseError);
  r.Stop();
  EXPECT_EQ(PendingPushes(lab), (std::vector<int64_t>{t, open}));
}

TEST(Archive, TwoLabsShareASubjectByCode) {
  MYOLIVE_NEED_POSTGRES(pg);
  const std::string archive_at = pg->NewDatabase();
  Database archive(archive_at);
  std::vector<std::string> origins;
  for (const char* name : {"archive-lab-a.db", "archive-lab-b.db"}) {
    const std::string f = testing::TempDb(name);
    {
      Database lab(f);
      AddSubject(lab, [] { v1::SubjectRecord r; r.set_code("P1"); return r; }());
    }
    const int64_t t = RecordSyntheticTrial(f, std::string("walk in ") + name, 50, "P1");
    Database lab(f);
    origins.push_back(StoreOrigin(lab));
    PushTrial(lab, archive, t);
  }
  EXPECT_NE(origins[0], origins[1]);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM subjects"), 1);
  EXPECT_EQ(ListTrials(archive, {0, "", "P1"}).trials_size(), 2);
}

TEST(Archiver, ShowsWhatIsPendingWhileTheArchiveIsDownThenPushesIt) {
  MYOLIVE_NEED_POSTGRES(pg);
  const std::string archive_at = pg->NewDatabase();
  const std::string lab_file = testing::TempDb("archiver-lab.db");
  const int64_t t1 = RecordSyntheticTrial(lab_file, "a", 300), t2 = RecordSyntheticTrial(lab_file, "b", 300);
  pg->Stop();
  std::vector<std::string> lines;
  std::mutex mu;
  ArchiverOptions o;
  o.poll_s = 0.05, o.retry_max_s = 0.2;
  o.log = [&](const std::string& l) { std::lock_guard<std::mutex> lock(mu); lines.push_back(l); };
  Archiver archiver(lab_file, archive_at + " password=hunter2", o);
  EXPECT_TRUE(testing::WaitUntil([&] { return !archiver.status().last_error().empty(); }, 10s));
  v1::ArchiveStatus s = archiver.status();
  EXPECT_EQ(s.pending(), 2u);
  EXPECT_FALSE(s.connected());
  EXPECT_EQ(s.archive().find("hunter2"), std::string::npos) << s.archive();
  pg->Start();
  EXPECT_TRUE(testing::WaitUntil([&] { return archiver.status().pushed() == 2; }, 20s)) << archiver.status().last_error();
  s = archiver.status();
  EXPECT_EQ(s.pending(), 0u);
  EXPECT_TRUE(s.connected());
  EXPECT_TRUE(s.last_error().empty());
  Database lab(lab_file), archive(archive_at);
  EXPECT_EQ(Count(archive, "SELECT count(*) FROM trials"), 2);
  ExpectSame(lab, t1, archive, ListTrials(archive, {0, "a"}).trials(0).id());
  ExpectSame(lab, t2, archive, ListTrials(archive, {0, "b"}).trials(0).id());
  std::lock_guard<std::mutex> lock(mu);
  ASSERT_GE(lines.size(), 3u);
  EXPECT_NE(lines[0].find("retrying"), std::string::npos) << lines[0];
}

}  // namespace
}  // namespace myolive::storage
