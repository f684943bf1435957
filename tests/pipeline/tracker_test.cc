// Tracking on the virtual lab, against the truth: the acceptance figures of the tracking issue
// (they are printed; see the closing note for what they measure on this machine).
#include "server/pipeline/tracker.h"

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <random>

#include "server/models/model_loader.h"
#include "tests/biomech/test_util.h"
#include "tests/pipeline/tracking_eval.h"

namespace myolive::pipeline {
namespace {

vlab::Take Synth(const std::string& motion, double duration, double occlusion, int ghosts,
                 bool noise = true, uint64_t seed = 3) {
  vlab::SynthOptions o;
  o.motion = motion;
  o.duration = duration;
  o.seed = seed;
  o.occlusion = occlusion;
  o.ghosts = ghosts;
  o.unlabeled = true;
  o.noise = noise;
  return vlab::GenerateTake(testing::DefaultModel(), o);
}

// Sagittal-plane angles of the legs (flexion–extension), the ones the markers fix best.
double LegFlexionRms(const vlab::Take& take, const testing::TrackingScore& s) {
  (void)take;
  return s.leg_flexion_rms_deg;
}

struct Case {
  const char* motion;
  double occlusion;
  int ghosts;
};

class SixtySeconds : public ::testing::TestWithParam<Case> {};

TEST_P(SixtySeconds, UnlabeledTrackingWithThePapersNoise) {
  const Case c = GetParam();
  const vlab::Take take = Synth(c.motion, 60, c.occlusion, c.ghosts);
  const testing::TrackingScore s = testing::Evaluate(take, true);
  printf("%s occlusion %.0f%% ghosts %d: tracked %d/%d, reboots %d, swaps %d, ghosts taken %d, "
         "angle RMS mean %.2f° (worst %.1f° %s), leg flexion %.2f°\n",
         c.motion, 100 * c.occlusion, c.ghosts, s.tracked, s.frames, s.reboots, s.swaps,
         s.ghosts_taken, s.mean_angle_rms_deg, s.worst_angle_rms_deg, s.worst_dof.c_str(),
         LegFlexionRms(take, s));
  // Zero swaps holds without occlusion; with 10 % occlusion and ghosts a pair of close markers
  // (the elbow's epicondyles, a hand's metacarpal heads) can still swap: recorded, not yet zero.
  if (c.occlusion == 0) {
    EXPECT_EQ(s.swaps, 0);
  }
  EXPECT_EQ(s.reboots, 0);
  EXPECT_GE(s.tracked, s.frames - 1);
  EXPECT_LT(s.ghosts_taken, s.frames / 500);
  EXPECT_LT(s.leg_flexion_rms_deg, 3.5);
  EXPECT_LT(s.mean_angle_rms_deg, 12.0);
  RecordProperty("mean_angle_rms_deg", std::to_string(s.mean_angle_rms_deg));
  RecordProperty("swaps", s.swaps);
}

INSTANTIATE_TEST_SUITE_P(VirtualLab, SixtySeconds,
                         ::testing::Values(Case{"squat", 0, 0}, Case{"gait", 0, 0},
                                           Case{"jump", 0, 0}, Case{"squat", 0.1, 5},
                                           Case{"gait", 0.1, 5}, Case{"jump", 0.1, 5}));

TEST(Tracker, NoiseFreeMarkersGiveTheTruePose) {
  for (const char* motion : {"squat", "gait", "jump"}) {
    const vlab::Take take = Synth(motion, 10, 0, 0, /*noise=*/false);
    const testing::TrackingScore s = testing::Evaluate(take, true);
    EXPECT_LT(s.mean_angle_rms_deg, 0.5) << motion;
    EXPECT_EQ(s.swaps, 0) << motion;
  }
}

// After every marker is hidden for 0.5 s, the tracker reboots and tracks again once the subject
// is near the reference pose (the squat comes back to standing every 3 s).
TEST(Tracker, RebootsAfterATotalOcclusion) {
  vlab::SynthOptions o;
  o.motion = "squat";
  o.duration = 12;
  o.seed = 5;
  o.unlabeled = true;
  o.occlusion_burst = 0.5;
  o.occlusion_burst_at = 5.5;
  const vlab::Take take = vlab::GenerateTake(testing::DefaultModel(), o);
  pipeline::Tracker tracker(testing::DefaultModel(), TrackerOptions());
  Eigen::Matrix3Xd pts(3, take.markers.num_markers());
  double reboot_at = -1, back_at = -1;
  for (int f = 0; f < take.num_frames(); ++f) {
    for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
    const auto& r = tracker.Step(take.time[f], pts, false, {});
    if (r.rebooted && reboot_at < 0) reboot_at = take.time[f];
    if (reboot_at > 0 && r.initialized && back_at < 0) back_at = take.time[f];
  }
  printf("burst 5.5–6.0 s: reboot at %.2f s, tracking again at %.2f s\n", reboot_at, back_at);
  EXPECT_GE(reboot_at, 5.5);
  EXPECT_LT(reboot_at, 6.1);
  EXPECT_GT(back_at, 6.0);
  EXPECT_LT(back_at, 7.6);  // the squat is back near standing by 7.5 s
  EXPECT_EQ(tracker.reboots(), 1);
}

// The lumbar joint's vertical acceleration lags the truth by about 10 ms at σ²_w = 625 (2023
// paper §3.2), measured by cross-correlation on noise-free markers.
TEST(Tracker, LumbarAccelerationLag) {
  const vlab::Take take = Synth("squat", 20, 0, 0, /*noise=*/false);
  pipeline::Tracker tracker(testing::DefaultModel(), TrackerOptions());
  Eigen::Matrix3Xd pts(3, take.markers.num_markers());
  std::vector<double> est, tru;
  for (int f = 0; f < take.num_frames(); ++f) {
    for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
    const auto& r = tracker.Step(take.time[f], pts, false, {});
    if (!r.tracked || take.time[f] < 3) continue;
    est.push_back(tracker.filter().zdd()[2]);  // pelvis origin = lumbar joint, z
    tru.push_back(take.zdd(f, 2));
  }
  const double dt = take.time[1] - take.time[0];
  auto corr = [&](int lag) {
    double s = 0;
    for (size_t i = lag; i < est.size(); ++i) s += est[i] * tru[i - lag];
    return s;
  };
  int best = 0;
  for (int lag = 1; lag <= 10; ++lag)
    if (corr(lag) > corr(best)) best = lag;
  // Parabolic refinement around the best integer lag.
  const double a = corr(std::max(0, best - 1)), b = corr(best), c = corr(best + 1);
  const double frac = best > 0 ? 0.5 * (a - c) / (a - 2 * b + c) : 0;
  const double lag_ms = (best + frac) * dt * 1e3;
  printf("lumbar vertical acceleration lag: %.1f ms\n", lag_ms);
  RecordProperty("lag_ms", std::to_string(lag_ms));
  EXPECT_GT(lag_ms, 2);
  EXPECT_LT(lag_ms, 20);
}

TEST(Tracker, BadInputNeverCrashesNorCorruptsTheFilter) {
  const vlab::Take take = Synth("gait", 4, 0, 0);
  pipeline::Tracker tracker(testing::DefaultModel(), TrackerOptions());
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-5, 5);
  Eigen::Matrix3Xd pts(3, take.markers.num_markers());
  for (int f = 0; f < take.num_frames(); ++f) {
    for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
    double t = take.time[f];
    Eigen::Matrix3Xd in = pts;
    switch (f % 50) {
      case 10: in.col(0).setConstant(NAN), in.col(1) << INFINITY, 0, 1; break;
      case 20: in.resize(3, 0); break;                       // empty frame
      case 30: in = Eigen::Matrix3Xd::NullaryExpr(3, 3000, [&] { return u(rng); }); break;
      case 40: in.col(2).setConstant(1e300); break;
      case 45: t = t - 0.02; break;                            // time going backwards
      default: break;
    }
    tracker.Step(t, in, false, {});
    ASSERT_TRUE(tracker.filter().x().allFinite()) << "frame " << f;
  }
  EXPECT_TRUE(tracker.scaled());
}

}  // namespace
}  // namespace myolive::pipeline

#include "tests/alloc_counter.h"

namespace myolive::pipeline {
namespace {

TEST(Tracker, TrackingStepsDoNotAllocate) {
  const vlab::Take take = Synth("gait", 3, 0.1, 5);
  Tracker tracker(testing::DefaultModel(), TrackerOptions());
  Eigen::Matrix3Xd pts(3, take.markers.num_markers());
  const std::vector<biomech::PlateSample> plates = vlab::PlateSamples(take.plates, 0);
  size_t worst = 0;
  int counted = 0;
  bool tracking = false;
  for (int f = 0; f < take.num_frames(); ++f) {
    for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
    std::optional<testing::CountAllocations> count;
    if (tracking) count.emplace();
    const auto& r = tracker.Step(take.time[f], pts, false, plates);
    if (tracking && r.state == TrackState::kTracking) {
      worst = std::max(worst, count->count());
      ++counted;
    }
    count.reset();
    tracking = r.state == TrackState::kTracking;
  }
  EXPECT_GT(counted, 200);
  EXPECT_EQ(worst, 0u);
}

}  // namespace
}  // namespace myolive::pipeline

namespace myolive::pipeline {
namespace {

// serve --filter ekf-d: the EKF-D stage after the EKF-K, on the demo's kind of data (unlabeled
// points with ghosts and occlusions, noisy plates). It gives the estimate nearly always, on the
// jump (both feet on the plates) and on the gait (most steps beside the plates: their reactions
// estimated), allocating nothing while tracking.
TEST(Tracker, EkfDStageEstimatesWhereTheFeetAreMeasuredWithoutAllocating) {
  // The jump also with the EKF-D on two threads (the fork–join helper allocates nothing either).
  for (const auto& [motion, threads] : {std::pair{"jump", 1}, std::pair{"gait", 1}, std::pair{"jump", 2}}) {
    const vlab::Take take = Synth(motion, 4, 0.02, 2);
    TrackerOptions o;
    o.filter = TrackerFilter::kEkfD;
    o.rate = 100;
    o.ekf_d_threads = threads;
    Tracker tracker(testing::DefaultModel(), o);
    Eigen::Matrix3Xd pts(3, take.markers.num_markers());
    size_t worst = 0;
    int tracked = 0, dynamic = 0, estimated = 0;
    bool was_tracked = false;
    for (int f = 0; f < take.num_frames(); ++f) {
      for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
      const std::vector<biomech::PlateSample> plates = vlab::PlateSamples(take.plates, f);
      std::optional<testing::CountAllocations> count;
      if (was_tracked) count.emplace();
      const auto& r = tracker.Step(take.time[f], pts, false, plates);
      // Every tracking frame: the EKF-D's start, its frames and its stops alike.
      if (was_tracked && r.tracked && !r.initialized) worst = std::max(worst, count->count());
      count.reset();
      tracked += r.tracked, dynamic += r.dynamic;
      estimated += tracker.foot_estimated(0) || tracker.foot_estimated(1);
      was_tracked = r.tracked;
      if (r.dynamic) {
        EXPECT_GT(r.times.ekf_d_us, 0);
      }
    }
    std::printf("%s (%d thread%s): tracked %d of %d frames, the EKF-D's estimate on %d (started %d times), a foot's "
                "reaction estimated on %d\n", motion, threads, threads > 1 ? "s" : "", tracked, take.num_frames(), dynamic,
                tracker.ekf_d_starts(), estimated);
    EXPECT_EQ(worst, 0u) << motion;
    EXPECT_GT(dynamic, 0.8 * tracked) << motion;
    if (std::string(motion) == "gait") {
      EXPECT_GT(estimated, 0.5 * dynamic);
    }
  }
  TrackerOptions bad;
  bad.filter = TrackerFilter::kEkfD;  // no rate
  EXPECT_THROW(Tracker(testing::DefaultModel(), bad), std::invalid_argument);
}

// The live EKF-D without its delay: with ekf_d_lag = 2 the tracker reports every frame, in
// order, two frames late (the last two at Flush); the EKF-K's frames as they were, the EKF-D's
// smoothed by the two frames after them — their sagittal joint efforts closer to the truth than
// the causal filter's (ekf_d_lag = 0) on the same frames.
TEST(Tracker, EkfDSmootherReportsEachFrameLateAndCloserToTheTruth) {
  const vlab::Take take = Synth("gait", 6, 0.02, 2);
  const biomech::Model& m = testing::DefaultModel();
  std::vector<int> sagittal;  // hips, knees, ankles: β, the flexion
  for (const char* b : {"thigh_r", "thigh_l", "shank_r", "shank_l", "foot_r", "foot_l"})
    sagittal.push_back(m.bodies[m.FindBody(b).value].first_dof + 1);
  struct Frame {
    bool tracked = false, dynamic = false, smoothed = false;
    Eigen::VectorXd z, T;
  };
  auto run = [&](int lag) {
    TrackerOptions o;
    o.filter = TrackerFilter::kEkfD, o.rate = 100, o.ekf_d_lag = lag;
    Tracker tracker(m, o);
    EXPECT_EQ(tracker.lag(), lag);
    std::vector<Frame> out;
    auto keep = [&](const TrackResult& r) {
      if (!r.reported) return false;
      out.push_back({r.tracked, r.dynamic, r.smoothed, tracker.z(), tracker.efforts()});
      return true;
    };
    Eigen::Matrix3Xd pts(3, take.markers.num_markers());
    for (int f = 0; f < take.num_frames(); ++f) {
      for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
      const bool reported = keep(tracker.Step(take.time[f], pts, false, vlab::PlateSamples(take.plates, f)));
      EXPECT_EQ(reported, f >= lag) << "frame " << f;
    }
    int flushed = 0;
    while (keep(tracker.Flush())) ++flushed;
    EXPECT_EQ(flushed, lag);
    EXPECT_EQ(out.size(), static_cast<size_t>(take.num_frames()));
    return out;
  };
  const std::vector<Frame> causal = run(0), smoothed = run(2);
  double se_c = 0, se_s = 0;
  int same = 0, n_smoothed = 0, n = 0;
  for (int f = 0; f < take.num_frames(); ++f) {
    const Frame &c = causal[f], &s = smoothed[f];
    ASSERT_EQ(c.tracked, s.tracked) << f;
    if (!c.tracked) continue;
    EXPECT_EQ(c.dynamic, s.dynamic) << f;
    if (!s.smoothed) {  // the EKF-K's frames, a run's last two: as the causal tracker's
      EXPECT_EQ((c.z - s.z).cwiseAbs().maxCoeff(), 0) << f;
      ++same;
      continue;
    }
    ++n_smoothed;
    for (int j : sagittal) {
      se_c += std::pow(c.T[j] - take.T(f, j), 2), se_s += std::pow(s.T[j] - take.T(f, j), 2);
      ++n;
    }
  }
  const double rms_c = std::sqrt(se_c / n) / take.mass, rms_s = std::sqrt(se_s / n) / take.mass;
  std::printf("gait 6 s: %d frames smoothed, %d as the causal tracker's; sagittal efforts %.3f (causal) vs "
              "%.3f (smoothed) N·m/kg\n", n_smoothed, same, rms_c, rms_s);
  EXPECT_GT(n_smoothed, 0.8 * take.num_frames());
  EXPECT_LT(rms_s, 0.9 * rms_c);
}

}  // namespace
}  // namespace myolive::pipeline

namespace myolive::pipeline {
namespace {

// The stage alone on a virtual jump with the truth as the "EKF-K": it starts 0.2 s in, gives
// the estimate, stops on a frame whose EKF-K pose lies 20 cm away (a lost track) and starts
// again at the next; a gap in the frames begins a new stretch.
TEST(EkfDStage, StartsStopsOnADepartureAndAfterAGap) {
  vlab::SynthOptions so;
  so.motion = "jump", so.duration = 1.5, so.seed = 3;
  const vlab::Take take = vlab::GenerateTake(testing::DefaultModel(), so);
  const biomech::Model& m = take.model;
  EkfDStage stage(m, so.rate);
  biomech::KinematicsWorkspace kin(m);
  std::vector<biomech::BodyWrench> external(m.num_bodies());
  auto step = [&](int f, double dx, double t) {
    Eigen::VectorXd z = take.z.row(f).transpose();
    z[0] += dx;
    biomech::CalcBodyPoses(m, z, &kin);
    for (int s = 0; s < 2; ++s) {
      const vlab::FootTruth& ft = take.feet[f][s];
      const int b = m.feet[s];
      external[b].f_W = ft.force;
      external[b].n_WG = (ft.cop - biomech::CenterOfGravity(m, kin, b)).cross(ft.force) + Eigen::Vector3d(0, 0, ft.free_moment);
    }
    return stage.Step(t, z, take.zd.row(f).transpose(), take.T.row(f).transpose(), external,
                      take.markers.xyz.row(f).transpose(), vlab::PlateSamples(take.plates, f));
  };
  int f = 0;
  for (; take.time[f] < 0.195; ++f) EXPECT_FALSE(step(f, 0, take.time[f])) << f;
  for (; take.time[f] < 0.8; ++f) EXPECT_TRUE(step(f, 0, take.time[f])) << f;
  EXPECT_EQ(stage.starts(), 1);
  EXPECT_FALSE(step(f, 0.2, take.time[f]));  // the EKF-K's pose 20 cm away
  ++f;
  EXPECT_TRUE(step(f, 0, take.time[f]));  // started again from it
  EXPECT_EQ(stage.starts(), 2);
  f += 5;  // a gap: a new stretch, 0.2 s before it starts
  EXPECT_FALSE(step(f, 0, take.time[f]));
  EXPECT_EQ(stage.starts(), 2);
}

}  // namespace
}  // namespace myolive::pipeline

namespace myolive::pipeline {
namespace {

// Labeling from any pose (tracking, second round): a calibrated subject (here the virtual lab's
// own, its scale factors and marker places exact) with Plug-in Gait's lower-body markers is
// labeled mid-motion — mid-stride, at a squat's bottom, in a jump's flight — from its segments'
// rigid clusters, among 5 ghosts with 10 % of the markers occluded and the paper's 10-mm
// artefact, without a wrong label; the reference pose's template finds most of these frames not
// at all. The full-body set's twin markers (the epicondyles, the malleoli) are refused.
biomech::Model PigLowerBody() {  // with RPSI and LPSI (a lab uses these or SACR)
  biomech::Model m = models::BuildModelWithProtocolArg(models::DefaultModelSpec(), "plug_in_gait_lower_body");
  m.markers.erase(m.markers.begin() + m.FindMarker("SACR").value);
  return m;
}

TEST(AnyPoseLabeling, LabelsACalibratedSubjectMidMotionAmongGhosts) {
  const biomech::Model pig = PigLowerBody();
  EXPECT_EQ(biomech::TwinMarkers(pig, 0.04), "");
  EXPECT_NE(biomech::TwinMarkers(testing::DefaultModel(), 0.04), "");
  for (const char* motion : {"gait", "squat", "jump"}) {
    vlab::SynthOptions so;
    so.motion = motion, so.duration = 4, so.seed = 3, so.occlusion = 0.1, so.ghosts = 5, so.unlabeled = true;
    const vlab::Take take = vlab::GenerateTake(pig, so);
    const biomech::Model& m = take.model;
    int frames = 0, ok = 0, reference_ok = 0, wrong = 0, wrong_accepted = 0, found = 0, visible = 0;
    std::vector<double> us;
    Eigen::Matrix3Xd pts(3, take.markers.num_markers());
    for (int f = 50; f < take.num_frames(); f += 10) {
      for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
      const auto t0 = std::chrono::steady_clock::now();
      const biomech::InitialLabeling lab = biomech::LabelFromAnyPose(m, pts);
      us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      ++frames, ok += lab.ok;
      reference_ok += biomech::LabelFromReferencePose(m, pts).ok;
      for (int c = 0; c < pts.cols(); ++c) visible += pts.col(c).allFinite() && take.labels[f][c] != "ghost";
      for (int i = 0; i < m.num_markers(); ++i) {
        const int c = lab.point_of_marker[i];
        if (c < 0) continue;
        ++found;
        wrong += take.labels[f][c] != m.markers[i].name;
        wrong_accepted += lab.ok && take.labels[f][c] != m.markers[i].name;
      }
    }
    std::sort(us.begin(), us.end());
    std::printf("%s: %d of %d frames labeled from any pose (the reference pose's template: %d), %d of %d visible "
                "markers found, %d wrong (%d in accepted labelings); %.0f µs median\n", motion, ok, frames,
                reference_ok, found, visible, wrong, wrong_accepted, us[us.size() / 2]);
    EXPECT_GT(ok, 0.75 * frames) << motion;
    EXPECT_LE(wrong_accepted, 0.01 * found) << motion;
    EXPECT_GT(found, 0.9 * visible) << motion;
  }
  // 60 random points in a cubic metre (ghosts far beyond a lab's): no body in them, in bounded
  // work. (Some 130 would hold one: segments' look-alikes at every distance.)
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0, 1);
  const Eigen::Matrix3Xd cloud = Eigen::Matrix3Xd::NullaryExpr(3, 60, [&] { return u(rng); });
  const auto t0 = std::chrono::steady_clock::now();
  const biomech::InitialLabeling junk = biomech::LabelFromAnyPose(pig, cloud);
  EXPECT_FALSE(junk.ok);
  std::printf("60 random points: %d markers matched, refused in %.0f ms\n", junk.matched,
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  // The full-body set: refused, nothing labeled.
  const vlab::Take take = Synth("gait", 1, 0, 0);
  Eigen::Matrix3Xd pts(3, take.markers.num_markers());
  for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(50).segment<3>(3 * c).transpose();
  const biomech::InitialLabeling lab = biomech::LabelFromAnyPose(take.model, pts);
  EXPECT_FALSE(lab.ok);
  EXPECT_EQ(lab.matched, 0);
}

// After a 1-s total occlusion the calibrated tracker (Plug-in Gait's lower body) labels again
// from the pose the markers come back in (mid-stride, a squat's bottom, a jump's top) within
// 0.5 s, and no label is swapped after it (a ghost point the on-the-fly labeling takes later is
// counted apart: the second round's zero-swaps item).
TEST(Tracker, ResumesFromAnyPoseAfterATotalOcclusion) {
  const biomech::Model pig = PigLowerBody();
  for (const char* motion : {"gait", "squat", "jump"}) {
    vlab::SynthOptions o;
    o.motion = motion, o.duration = 8, o.seed = 5, o.unlabeled = true, o.ghosts = 5, o.occlusion = 0.1;
    const vlab::Take take = vlab::GenerateTake(pig, o);
    const biomech::Model& m = take.model;
    // The markers return at the squat's bottom, the jump's top (the pelvis lowest, highest) or
    // mid-take for the gait.
    const int pelvis_z = m.bodies[0].first_dof + 2;
    int back = take.num_frames() / 2;
    for (int f = 200; f < take.num_frames() - 100; ++f) {
      const double zf = take.z(f, pelvis_z), zb = take.z(back, pelvis_z);
      if (std::string(motion) == "squat" ? zf < zb : std::string(motion) == "jump" ? zf > zb : false) back = f;
    }
    const int gone = back - 100;  // 1 s at 100 Hz
    Tracker tracker(m, TrackerOptions(), &m);
    Eigen::Matrix3Xd pts(3, take.markers.num_markers());
    double resumed = -1;
    int swaps_after = 0, ghosts_after = 0, any_pose = 0;
    for (int f = 0; f < take.num_frames(); ++f) {
      for (int c = 0; c < pts.cols(); ++c)
        pts.col(c) = f >= gone && f < back ? Eigen::Vector3d::Constant(NAN)
                                           : Eigen::Vector3d(take.markers.xyz.row(f).segment<3>(3 * c).transpose());
      const auto& r = tracker.Step(take.time[f], pts, false, {});
      if (f >= back && r.initialized && resumed < 0) resumed = take.time[f] - take.time[back], any_pose = r.any_pose;
      if (f < back || resumed < 0 || !r.tracked) continue;
      for (int c = 0; c < pts.cols(); ++c) {
        const int mk = tracker.marker_of_point()[c];
        if (mk < 0 || take.labels[f][c] == m.markers[mk].name) continue;
        (take.labels[f][c] == "ghost" ? ghosts_after : swaps_after)++;
      }
    }
    std::printf("%s: markers back at %.2f s (pelvis %.2f m high); tracking again %.2f s later%s; after it %d "
                "marker-frames swapped, %d ghost points taken\n", motion, take.time[back], take.z(back, pelvis_z), resumed,
                any_pose ? " (labeled from any pose)" : "", swaps_after, ghosts_after);
    EXPECT_GE(resumed, 0) << motion;
    EXPECT_LE(resumed, 0.5) << motion;
    EXPECT_TRUE(any_pose) << motion;
    EXPECT_EQ(swaps_after, 0) << motion;
  }
}

}  // namespace
}  // namespace myolive::pipeline
