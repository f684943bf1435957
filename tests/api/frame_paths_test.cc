// One per-frame chain (live-stream issue, section 4): the live runtime, reprocessing a recorded
// trial and the offline runner give the same frames from the same raw frames, bit for bit (but
// for the wall-clock stage times and arrival stamps, which only the live path has).
#include <gtest/gtest.h>

#include <google/protobuf/util/message_differencer.h>

#include <condition_variable>
#include <filesystem>
#include <mutex>

#include "drivers/virtual_lab/live_source.h"
#include "server/api/reprocess.h"
#include "server/app/offline.h"
#include "server/biomech/clinical.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "formats/opensim_files.h"
#include "server/pipeline/offline.h"
#include "server/pipeline/runtime.h"
#include "storage/recorder.h"
#include "storage/trials.h"
#include "tests/biomech/test_util.h"
#include "tests/storage/temp_db.h"
#include "tests/wait_until.h"

namespace myolive::api {
namespace {

// Hands out the frames one at a time, each once the frame `lag` before it has been published
// (the EKF-D's smoother reports frames that late), so that the live path's queue drops nothing.
class LockstepSource : public pipeline::FrameSource {
 public:
  LockstepSource(std::vector<pipeline::SourceFrame> frames, size_t lag) : frames_(std::move(frames)), lag_(lag) {}
  std::string name() const override { return "lockstep"; }
  double rate() const override { return 100; }
  bool Next(pipeline::SourceFrame* f) override {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return stop_ || published_ + lag_ >= next_; });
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
  const size_t lag_;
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

// The frames as the live runtime publishes them (a recorder given: recorded too): all but the
// last `lag` (the EKF-D's smoother still holds them when the source ends).
std::vector<v1::Frame> LiveFrames(const std::vector<pipeline::SourceFrame>& frames, const pipeline::TrackerOptions& o,
                                  storage::Recorder* recorder = nullptr, int* calibrations = nullptr) {
  const size_t lag = o.filter == pipeline::TrackerFilter::kEkfD ? o.ekf_d_lag : 0;
  auto source = std::make_unique<LockstepSource>(frames, lag);
  LockstepSource* lockstep = source.get();
  pipeline::Runtime runtime(testing::DefaultModel(), o, std::move(source), false);
  if (recorder)
    runtime.SetRecord([&](const v1::RawFrame& raw, std::shared_ptr<const std::string> m) { recorder->Push(raw, std::move(m)); });
  std::mutex mu;
  std::condition_variable cv;
  std::vector<v1::Frame> live;
  runtime.Start([&](std::shared_ptr<const std::string> bytes, auto) {
    v1::ServerMessage m;
    EXPECT_TRUE(m.ParseFromString(*bytes));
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
    EXPECT_TRUE(cv.wait_for(lock, std::chrono::seconds(120), [&] { return live.size() + lag == frames.size(); }));
  }
  runtime.Stop();
  if (calibrations) *calibrations = static_cast<int>(runtime.last_calibration().generation);
  return live;
}

// A take's frames as recorded (float).
std::vector<pipeline::SourceFrame> AsRecorded(const std::vector<pipeline::SourceFrame>& in) {
  std::vector<pipeline::SourceFrame> frames;
  for (const pipeline::SourceFrame& f : in) {
    v1::RawFrame raw;
    pipeline::EncodeRawFrame(frames.size(), f, &raw);
    frames.emplace_back();
    pipeline::DecodeRawFrame(raw, &frames.back());
  }
  return frames;
}

// The same frames from `process`, the live runtime (recorded) and reprocessing the recording.
void ExpectTheSameFramesOnEveryPath(const pipeline::TrackerOptions& o, const ReprocessOptions& ro, const char* db,
                                    std::vector<v1::Frame>* frames_out = nullptr) {
  const biomech::Model& model = testing::DefaultModel();
  // 4 s of the virtual lab's gait (unlabeled, ghosts, occlusions, plates), as recorded: float.
  const vlab::LiveSource lab(model, 7, {{"gait", 4}});
  const std::vector<pipeline::SourceFrame> frames = AsRecorded(lab.frames());

  // Offline (`process`).
  std::vector<v1::Frame> offline;
  pipeline::RunOffline(model, o, frames, false, nullptr, [&](const v1::Frame& f) { offline.push_back(WithoutClocks(f)); });
  ASSERT_EQ(offline.size(), frames.size());
  for (size_t i = 0; i < offline.size(); ++i) ASSERT_EQ(offline[i].number(), i);

  // Live, recorded as a trial (its last frames held by a lag are not published).
  const std::string path = testing::TempDb(db);
  storage::Database database(path);
  storage::Recorder recorder(path);
  storage::TrialSpec spec;
  spec.name = "walk";
  spec.camera_rate = 100;
  spec.filter = ro.filter;
  spec.settings = "{\"subjectMass\":70}";
  const int64_t trial = recorder.Start(spec);
  int calibrations = 0;
  const std::vector<v1::Frame> live = LiveFrames(frames, o, &recorder, &calibrations);
  recorder.Stop();
  EXPECT_EQ(calibrations, 1);  // the subject scaled once, its calibration kept (reported late or not)
  ExpectSameFrames(live, std::vector<v1::Frame>(offline.begin(), offline.begin() + live.size()), "live vs offline");

  // Reprocessing the recorded trial's raw frames (every one: the lag's last at the end).
  Reprocessor reprocessor(path, model);
  const int64_t again = reprocessor.Start(trial, ro, "test");
  myolive::testing::WaitUntil([&] { return storage::GetTrial(database, again)->state() != "processing"; },
                              std::chrono::seconds(120), std::chrono::milliseconds(20));
  ASSERT_EQ(storage::GetTrial(database, again)->state(), "done");
  std::vector<v1::Frame> reprocessed = storage::ReadResultFrames(database, again, -1e300, 1e300);
  ASSERT_EQ(reprocessed.size(), frames.size());
  for (v1::Frame& f : reprocessed) f = WithoutClocks(f);
  // The stored form of the live frames (without what the model recomputes).
  std::vector<v1::Frame> stored_live;
  for (const v1::Frame& f : live) {
    v1::Frame c = f;
    storage::CompactForStorage(&c);
    storage::ExpandFromStorage(&c);
    stored_live.push_back(c);
  }
  reprocessed.resize(stored_live.size());
  ExpectSameFrames(reprocessed, stored_live, "reprocessed vs live");
  if (frames_out) *frames_out = std::move(offline);
}

TEST(FramePaths, LiveReprocessingAndOfflineGiveTheSameFramesBitForBit) {
  pipeline::TrackerOptions o;
  o.subject_mass = 70;
  ExpectTheSameFramesOnEveryPath(o, ReprocessOptions{}, "frame_paths.db");
}

// With the EKF-D and its smoother every path reports each frame two frames late, under its own
// number: the same frames again.
TEST(FramePaths, TheEkfDsSmoothedFramesAreTheSameOnEveryPath) {
  pipeline::TrackerOptions o;
  o.subject_mass = 70;
  o.filter = pipeline::TrackerFilter::kEkfD, o.rate = 100;
  ASSERT_EQ(o.ekf_d_lag, 2);
  ReprocessOptions ro;
  ro.filter = "ekf-d";
  std::vector<v1::Frame> frames;
  ExpectTheSameFramesOnEveryPath(o, ro, "frame_paths_ekf_d.db", &frames);
  int dynamic = 0;
  for (const v1::Frame& f : frames) dynamic += f.quality().ekf_d();
  EXPECT_GT(dynamic, static_cast<int>(frames.size()) / 2);
}

// The virtual lab's squat (the paper's noise, unlabeled points with ghosts and occlusions):
// the clinical knee flexion of the live stream equals `process`'s clinical.sto (the same
// chain), and the truth's within the tracking error.
TEST(FramePaths, TheSquatsClinicalKneeFlexionLiveEqualsProcessAndTheTruth) {
  const biomech::Model& model = testing::DefaultModel();
  vlab::SynthOptions so;
  so.motion = "squat", so.duration = 8, so.seed = 4, so.unlabeled = true, so.ghosts = 2, so.occlusion = 0.02;
  const vlab::Take take = vlab::GenerateTake(model, so);
  std::vector<pipeline::SourceFrame> taken;
  for (int f = 0; f < take.num_frames(); ++f) taken.push_back(vlab::SourceFrameOf(take, f));
  const std::vector<pipeline::SourceFrame> frames = AsRecorded(taken);
  pipeline::TrackerOptions o;
  o.subject_mass = take.mass;
  const std::vector<v1::Frame> live = LiveFrames(frames, o);
  const pipeline::OfflineOutput out = pipeline::RunOffline(model, o, frames, false);
  const std::string dir = ::testing::TempDir() + "/squat_clinical";
  std::filesystem::create_directories(dir);
  app::WriteClinicalFile(out, dir);
  const files::TimeSeries sto = files::ReadStorageFile(dir + "/clinical.sto");
  const int knee = sto.Column("RKneeAngles_X");
  ASSERT_GE(knee, 0);
  // The truth's knee flexion: the library on the true poses of the true subject.
  const biomech::ClinicalModel truth_clinical = biomech::MakeClinicalModel(take.model);
  biomech::KinematicsWorkspace kin(take.model);
  Eigen::VectorXd truth(biomech::kClinicalCount);
  size_t row = 0;
  double ss = 0, peak = 0, worst_file = 0;
  int n = 0;
  for (size_t i = 0; i < live.size(); ++i) {
    if (live[i].clinical_size() != biomech::kClinicalCount) continue;
    ASSERT_LT(row, static_cast<size_t>(sto.num_rows()));
    ASSERT_DOUBLE_EQ(sto.time[row], live[i].time());
    const double ours = live[i].clinical(biomech::kKneeAngles);
    worst_file = std::max(worst_file, std::abs(sto.data(row, knee) - ours));
    ++row;
    biomech::CalcBodyPoses(take.model, take.z.row(i).transpose(), &kin);
    biomech::CalcClinical(take.model, truth_clinical, kin, nullptr, take.mass, truth);
    peak = std::max(peak, ours);
    if (live[i].time() < 1) continue;  // the filter's start-up
    ss += std::pow(ours - truth[biomech::kKneeAngles], 2), ++n;
  }
  EXPECT_EQ(row, static_cast<size_t>(sto.num_rows())) << "every tracked frame, in both";
  EXPECT_LT(worst_file, 1e-4) << "clinical.sto is the live stream's knee flexion (to its print precision)";
  const double rms = std::sqrt(ss / n);
  std::printf("squat: right knee flexion peaks at %.1f deg; live vs truth RMS %.2f deg over %d frames; "
              "clinical.sto vs live at most %.1e deg\n", peak, rms, n, worst_file);
  EXPECT_GT(peak, 60);
  EXPECT_LT(rms, 3.0);
}

}  // namespace
}  // namespace myolive::api
