// The instrumented treadmill (gait-cycle issue): a minute of the virtual lab's treadmill, as the
// live source streams it (the belts' velocity in every frame), through the pipeline. Against the
// motion's truth: every plate (belt) event within 20 ms of the exact contact once walking; every
// stance that shared a belt with the other foot flagged not attributable (and given no
// kinetics), no other one flagged; each other step's first peak of the knee adduction moment
// against the truth's — the same clinical library on the true poses and the true ground
// reactions — within 5 %; walking speed in the belts' frame against the belts' speed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "drivers/virtual_lab/live_source.h"
#include "drivers/virtual_lab/motions.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "server/biomech/clinical.h"
#include "server/pipeline/offline.h"
#include "tests/biomech/test_util.h"

namespace myolive {
namespace {

struct TrueStance {
  int side;
  double strike, off = NAN;
  bool shared = false;     // a belt under this foot carried the other foot too
  double kam_first = NAN;  // N·m/kg, the first half of the stance's maximum
};

struct Figures {
  int missed = 0, plate_events = 0, kinematic_events = 0, startup_events = 0, strides = 0, shared = 0, flagged = 0,
      wrong_flags = 0, compared = 0, speeds = 0;
  double worst_plate = 0, worst_startup = 0, worst_kam = 0, median_kam = 0, worst_speed = 0, belt = 0;
  double kinematic_min = INFINITY, kinematic_max = -INFINITY;  // s, ours − truth
};

// Walking from here (s): the take's reference pose, the blend and a second from standing.
constexpr double kWalking = 3.5;

Figures RunTreadmill(const vlab::SynthOptions& o) {
  const vlab::Take take = vlab::GenerateTake(testing::DefaultModel(), o);
  const biomech::Model& m = take.model;
  const int n = take.num_frames();
  // The truth's stances, their sharing and first-peak KAM.
  std::vector<TrueStance> stances;
  for (const vlab::ContactEvent& e : take.events) {
    if (e.strike) stances.push_back({e.side, e.time});
    for (auto it = stances.rbegin(); !e.strike && it != stances.rend(); ++it)
      if (it->side == e.side && std::isnan(it->off)) {
        it->off = e.time;
        break;
      }
  }
  const auto motion = vlab::MakeMotion(vlab::MotionKind::kTreadmill, m);
  const biomech::ClinicalModel cm = biomech::MakeClinicalModel(m);
  biomech::KinematicsWorkspace kin(m);
  biomech::DynamicsWorkspace dyn(m);
  vlab::FrameTruth ft;
  Eigen::VectorXd clinical(biomech::kClinicalCount);
  for (int f = 0; f < n; ++f) {
    const double t = take.time[f];
    const auto& feet = take.feet[f];
    const bool shared = feet[0].force.z() > 1 && feet[1].force.z() > 1 && feet[0].plate == feet[1].plate;
    vlab::CalcFrameTruth(m, *motion, t, &kin, &dyn, &ft);
    biomech::CalcClinical(m, cm, kin, &dyn, take.mass, clinical);
    for (TrueStance& s : stances) {
      if (t < s.strike || !(t <= s.off)) continue;
      s.shared |= shared;
      const double kam = clinical[s.side * biomech::kClinicalPerSide + biomech::kKneeMoment + 1];
      if (t <= s.strike + 0.5 * (s.off - s.strike) && !(kam <= s.kam_first)) s.kam_first = kam;
    }
  }
  // The pipeline on what the live source streams.
  std::vector<pipeline::SourceFrame> frames;
  for (int f = 0; f < n; ++f) frames.push_back(vlab::SourceFrameOf(take, f));
  pipeline::TrackerOptions opt;
  opt.subject_mass = take.mass;
  const pipeline::OfflineOutput out = pipeline::RunOffline(testing::DefaultModel(), opt, frames, true, &m);
  EXPECT_GT(out.summary.tracked_frames(), n - 10);

  Figures r;
  for (const biomech::GaitEvent& e : out.events) {
    const bool strike = e.kind == biomech::GaitEventKind::kFootStrike;
    double err = INFINITY;
    for (const vlab::ContactEvent& c : take.events)
      if (c.side == e.side && c.strike == strike && std::abs(c.time - e.time) < std::abs(err)) err = e.time - c.time;
    if (e.source != biomech::GaitEventSource::kPlate) {  // a shared belt's: reported
      ++r.kinematic_events;
      r.kinematic_min = std::min(r.kinematic_min, err), r.kinematic_max = std::max(r.kinematic_max, err);
    } else if (e.time < kWalking) {
      ++r.startup_events, r.worst_startup = std::max(r.worst_startup, std::abs(err));
    } else {
      ++r.plate_events, r.worst_plate = std::max(r.worst_plate, std::abs(err));
      EXPECT_LT(std::abs(err), 0.020) << (strike ? "strike" : "off") << " side " << e.side << " at " << e.time;
    }
  }
  for (const vlab::ContactEvent& c : take.events) {  // a true contact without an event of ours
    bool found = false;
    for (const biomech::GaitEvent& e : out.events)
      found |= e.side == c.side && (e.kind == biomech::GaitEventKind::kFootStrike) == c.strike && std::abs(e.time - c.time) < 0.1;
    r.missed += !found;
  }
  r.belt = -take.ground_velocity.bottomRows(n / 2).col(0).mean();
  // The truth's walking speed over [a, b]: the pelvis's displacement in the belts' frame (its
  // lab displacement plus the belts' travel) over the time.
  std::vector<double> travel(n, 0.0);
  for (int f = 1; f < n; ++f)
    travel[f] = travel[f - 1] - 0.5 * (take.ground_velocity(f, 0) + take.ground_velocity(f - 1, 0)) / o.rate;
  auto true_speed = [&](double a, double b) {
    const int i = static_cast<int>(std::lround(a * o.rate)), j = static_cast<int>(std::lround(b * o.rate));
    return (take.z(j, 0) - take.z(i, 0) + travel[j] - travel[i]) / (take.time[j] - take.time[i]);
  };
  std::vector<double> kam_errors;
  for (const v1::GaitStride& g : out.strides) {
    const TrueStance* truth = nullptr;
    for (const TrueStance& s : stances)
      if (s.side == static_cast<int>(g.side()) && std::abs(s.strike - g.strike()) < 0.05) truth = &s;
    if (!truth || std::isnan(truth->off)) continue;
    ++r.strides;
    r.shared += truth->shared, r.flagged += g.not_attributable();
    r.wrong_flags += g.not_attributable() != truth->shared;
    EXPECT_EQ(g.not_attributable(), truth->shared) << "stride at " << g.strike() << " side " << g.side();
    if (g.not_attributable()) {
      EXPECT_FALSE(g.kinetics_measured());
      EXPECT_TRUE(std::isnan(g.kam_first()));
    } else if (g.kinetics_measured()) {
      kam_errors.push_back(std::abs(g.kam_first() / truth->kam_first - 1));
    }
    if (g.implausible().empty() && g.strike() > kWalking)
      ++r.speeds, r.worst_speed = std::max(r.worst_speed, std::abs(g.speed() / true_speed(g.strike(), g.next_strike()) - 1));
  }
  std::sort(kam_errors.begin(), kam_errors.end());
  r.compared = static_cast<int>(kam_errors.size());
  if (r.compared) r.worst_kam = kam_errors.back(), r.median_kam = kam_errors[kam_errors.size() / 2];
  std::printf("treadmill %.0f s, skin %.0f mm: %zu true contacts, %zu events, %d missed; %d belt events (worst %.1f ms; %d from standing, worst %.1f ms), %d "
              "kinematic (%+.0f…%+.0f ms); %d strides, %d shared stances, %d flagged (%d wrongly); first-peak KAM of %d strides, "
              "median %.1f %%, worst %.1f %%; speed of %d strides (belts %.3f m/s) vs the truth's, worst %.1f %%\n",
              o.duration, o.noise ? 1e3 * o.skin_noise : 0.0, take.events.size(), out.events.size(), r.missed, r.plate_events, 1e3 * r.worst_plate, r.startup_events,
              1e3 * r.worst_startup, r.kinematic_events, 1e3 * r.kinematic_min, 1e3 * r.kinematic_max, r.strides, r.shared, r.flagged, r.wrong_flags, r.compared,
              100 * r.median_kam, 100 * r.worst_kam, r.speeds, r.belt, 100 * r.worst_speed);
  return r;
}

TEST(Treadmill, BeltEventsCrossStepsFlaggedAndPerStepKneeAdductionMomentAgainstTheTruth) {
  vlab::SynthOptions o;
  o.motion = "treadmill", o.duration = 60, o.seed = 11;
  // The cameras' and the plates' noise (Table 1), no skin artefact: the per-step KAM within 5 %.
  o.skin_noise = 0;
  const Figures clean = RunTreadmill(o);
  EXPECT_GE(clean.shared, 40);  // 6 per 6.6-s cycle: the crossing stance and the two it meets
  EXPECT_EQ(clean.wrong_flags, 0);
  EXPECT_EQ(clean.missed, 0);
  EXPECT_GE(clean.compared, 40);
  EXPECT_LT(clean.worst_kam, 0.05);
  EXPECT_GT(clean.plate_events, 100);
  EXPECT_LT(clean.worst_speed, 0.02);
  // With the paper's skin artefact too (10 mm, low-passed at 1 Hz): events and flags as
  // before; the KAM's lever arm moves with the markers (reported, not held to 5 %).
  o.skin_noise = vlab::SynthOptions().skin_noise;
  const Figures paper = RunTreadmill(o);
  EXPECT_EQ(paper.wrong_flags, 0);
  EXPECT_EQ(paper.missed, 0);
  EXPECT_GT(paper.plate_events, 100);
  EXPECT_LT(paper.worst_speed, 0.05);
}

}  // namespace
}  // namespace myolive
