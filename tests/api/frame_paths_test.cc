// One per-frame chain (live-stream issue, section 4): the live runtime, reprocessing a recorded
// trial and the offline runner give the same frames from the same raw frames, bit for bit (but
// for the wall-clock stage times and arrival stamps, which only the live path has).
#include <gtest/gtest.h>

#include <google/protobuf/util/message_differencer.h>

#include <condition_variable>
#include <mutex>

#include "drivers/virtual_lab/live_source.h"
#include "server/api/reprocess.h"
#include "server/pipeline/offline.h"
#include "server/pipeline/runtime.h"
#include "storage/recorder.h"
#include "storage/trials.h"
#include "tests/biomech/test_util.h"
#include "tests/storage/temp_db.h"

namespace myolive::api {
namespace {

// Hands out the frames one at a time, each once the frame before it has been published, so
// that the live path's queue drops nothing.
class LockstepSource : public pipeline::FrameSource {
 public:
  explicit LockstepSource(std::vector<pipeline::SourceFrame> frames) : frames_(std::move(frames)) {}
  std::string name() const override { return "lockstep"; }
  double rate() const override { return 100; }
  bool Next(pipeline::SourceFrame* f) override {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return stop_ || published_ >= next_; });
    if (stop_ || next_ >= frames_.size()) return false;
    *f = frames_[next_++];
    return true;
  }
  void Stop() override {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
    cv_.notify_all();
  }
  void Published() {
    std::lock_guard<std::mutex> lock(mu_);
    ++published_;
    cv_.notify_all();
  }

 private:
  std::vector<pipeline::SourceFrame> frames_;
  std::mutex mu_;
  std::condition_variable cv_;
  size_t next_ = 0, published_ = 0;
  bool stop_ = false;
};

// What only the live path measures: wall-clock times.
v1::Frame WithoutClocks(v1::Frame f) {
  f.clear_timings();
  f.clear_latency_us();
  f.clear_arrival_steady_ns();
  return f;
}

void ExpectSameFrames(const std::vector<v1::Frame>& a, const std::vector<v1::Frame>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  int tracked = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    tracked += a[i].coordinates_size() > 0;
    if (a[i].SerializeAsString() == b[i].SerializeAsString()) continue;
    std::string diff;
    google::protobuf::util::MessageDifferencer d;
    d.ReportDifferencesToString(&diff);
    d.Compare(a[i], b[i]);
    FAIL() << what << ": frame " << i << " differs:\n" << diff.substr(0, 2000);
  }
  EXPECT_GT(tracked, static_cast<int>(a.size()) / 2) << what << ": the comparison must cover tracked frames";
}

TEST(FramePaths, LiveReprocessingAndOfflineGiveTheSameFramesBitForBit) {
  const biomech::Model& model = testing::DefaultModel();
  // 4 s of the virtual lab's gait (unlabeled, ghosts, occlusions, plates), as recorded: float.
  const vlab::LiveSource lab(model, 7, {{"gait", 4}});
  std::vector<pipeline::SourceFrame> frames;
  for (const pipeline::SourceFrame& f : lab.frames()) {
    v1::RawFrame raw;
    pipeline::EncodeRawFrame(frames.size(), f, &raw);
    frames.emplace_back();
    pipeline::DecodeRawFrame(raw, &frames.back());
  }
  pipeline::TrackerOptions o;
  o.subject_mass = 70;

  // Offline (`process`).
  std::vector<v1::Frame> offline;
  pipeline::RunOffline(model, o, frames, false, nullptr, [&](const v1::Frame& f) { offline.push_back(WithoutClocks(f)); });

  // Live, recorded as a trial.
  const std::string path = testing::TempDb("frame_paths.db");
  storage::Database db(path);
  storage::Recorder recorder(path);
  storage::TrialSpec spec;
  spec.name = "walk";
  spec.camera_rate = 100;
  spec.settings = "{\"subjectMass\":70}";
  const int64_t trial = recorder.Start(spec);
  auto source = std::make_unique<LockstepSource>(frames);
  LockstepSource* lockstep = source.get();
  pipeline::Runtime runtime(model, o, std::move(source), false);
  runtime.SetRecord([&](const v1::RawFrame& raw, std::shared_ptr<const std::string> m) { recorder.Push(raw, std::move(m)); });
  std::mutex mu;
  std::condition_variable cv;
  std::vector<v1::Frame> live;
  runtime.Start([&](std::shared_ptr<const std::string> bytes, auto) {
    v1::ServerMessage m;
    ASSERT_TRUE(m.ParseFromString(*bytes));
    if (!m.has_frame()) return;
    {
      std::lock_guard<std::mutex> lock(mu);
      live.push_back(WithoutClocks(m.frame()));
      cv.notify_all();
    }
    lockstep->Published();
  });
  {
    std::unique_lock<std::mutex> lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(120), [&] { return live.size() == frames.size(); }));
  }
  runtime.Stop();
  recorder.Stop();
  ExpectSameFrames(live, offline, "live vs offline");

  // Reprocessing the recorded trial's raw frames.
  Reprocessor reprocessor(path, model);
  const int64_t again = reprocessor.Start(trial, ReprocessOptions{}, "test");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (storage::GetTrial(db, again)->state() == "processing" && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(storage::GetTrial(db, again)->state(), "done");
  std::vector<v1::Frame> reprocessed = storage::ReadResultFrames(db, again, -1e300, 1e300);
  for (v1::Frame& f : reprocessed) f = WithoutClocks(f);
  // The stored form of the live frames (without what the model recomputes).
  std::vector<v1::Frame> stored_live;
  for (const v1::Frame& f : live) {
    v1::Frame c = f;
    storage::CompactForStorage(&c);
    storage::ExpandFromStorage(&c);
    stored_live.push_back(c);
  }
  ExpectSameFrames(reprocessed, stored_live, "reprocessed vs live");
}

}  // namespace
}  // namespace myolive::api
