#include "server/biomech/gait_cycles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace myolive::biomech {
namespace {

TEST(GaitCycles, NormalizationInterpolatesBetweenTheSamples) {
  // A line is interpolated exactly; outside the samples nothing is made up.
  std::vector<double> t, y;
  for (int i = 0; i <= 110; ++i) t.push_back(0.013 + 0.01 * i), y.push_back(3 - 2 * t.back());
  double out[kCyclePoints];
  NormalizeCycle(t.data(), y.data(), static_cast<int>(t.size()), 0.1, 1.0, out);
  for (int k = 0; k < kCyclePoints; ++k) EXPECT_NEAR(out[k], 3 - 2 * (0.1 + 0.9 * k / 100.0), 1e-12);
  NormalizeCycle(t.data(), y.data(), static_cast<int>(t.size()), 0.0, 1.0, out);
  EXPECT_TRUE(std::isnan(out[0]));  // 0 s precedes the first sample
  EXPECT_FALSE(std::isnan(out[2]));
}

// Strides of known timing at 100 Hz: right strikes every 1.1 s from 0.32 s (its foot off at 62 %
// of the stride), the left half a stride later; every right variable a sine of the cycle's phase.
// The normalized curves are that sine, the metrics the timing's.
TEST(GaitCycles, KnownCycleTimingGivesItsCurvesAndMetrics) {
  GaitCycles cycles;
  const double T = 1.1, t0 = 0.32, off = 0.62, speed = 1.3;
  auto phase = [&](double t) { return std::fmod(t - t0 + 10 * T, T) / T; };
  Eigen::VectorXd clinical(kClinicalCount);
  std::vector<GaitStride> complete, stance;
  std::vector<Eigen::MatrixXd> curves;
  for (int i = 0; i < 700; ++i) {
    const double t = i / 100.0, tp = (i - 1) / 100.0;
    std::vector<GaitEvent> events;
    for (int s = 0; s < 2; ++s) {
      const double start = t0 + 0.5 * T * s;
      for (int k = 0; k < 8; ++k) {
        const double strike = start + k * T, lift = strike + off * T;
        if (strike > tp && strike <= t) events.push_back({s, GaitEventKind::kFootStrike, GaitEventSource::kPlate, strike});
        if (lift > tp && lift <= t) events.push_back({s, GaitEventKind::kFootOff, GaitEventSource::kPlate, lift});
      }
    }
    std::sort(events.begin(), events.end(), [](const GaitEvent& a, const GaitEvent& b) { return a.time < b.time; });
    clinical.setConstant(NAN);
    for (int r = 0; r < kClinicalPerSide; ++r) clinical[r] = std::sin(2 * M_PI * phase(t)) + r;
    CycleFrame f;
    f.time = t;
    f.clinical = &clinical;
    f.velocity = Eigen::Vector3d(speed, 0, 0);
    // Heels: each still in its stance, the strides 2 × 0.7 m long, 0.1 m apart.
    for (int s = 0; s < 2; ++s) {
      const double k = std::floor((t - t0 - 0.5 * T * s) / T + 1e-9);
      f.heel[s] = Eigen::Vector3d(1.43 * k + 0.715 * s, s == 0 ? -0.05 : 0.05, 0);
    }
    f.vertical_load = {700.0, 700.0};
    f.body_weight = 700;
    const int n = cycles.Step(f, events.data(), static_cast<int>(events.size()));
    for (int j = 0; j < n; ++j) {
      (cycles.strides()[j].complete ? complete : stance).push_back(cycles.strides()[j]);
      if (cycles.strides()[j].complete && cycles.strides()[j].side == 0) curves.push_back(cycles.last_cycle(0).curves);
    }
  }
  ASSERT_GE(complete.size(), 8u);
  ASSERT_GE(curves.size(), 4u);
  for (const Eigen::MatrixXd& c : curves)
    for (int r = 0; r < kClinicalPerSide; ++r)
      for (int k = 0; k < kCyclePoints; ++k) {
        // Linear interpolation of a sine sampled at 10 ms: within (ωΔt)²/8.
        const double want = std::sin(2 * M_PI * k / 100.0) + r;
        if (k == 100) continue;  // the next cycle's phase 0 (the sine wraps there)
        ASSERT_NEAR(c(r, k), want, 5e-4) << "row " << r << " at " << k << " %";
      }
  for (const GaitStride& g : complete) {
    if (g.strike < t0 + 0.6 * T) continue;  // each side's first: the other foot had no stance yet
    EXPECT_NEAR(g.stride_time, T, 1e-12);
    EXPECT_NEAR(g.stance_pct, 100 * off, 1e-9);
    EXPECT_NEAR(g.step_time, 0.5 * T, 1e-12);
    EXPECT_NEAR(g.cadence, 60 / (0.5 * T), 1e-9);
    // Both down from each strike until the other's foot off: (off − 0.5) of the stride, twice.
    EXPECT_NEAR(g.double_support_pct, 2 * 100 * (off - 0.5), 1e-9);
    EXPECT_NEAR(g.stride_length, 1.43, 1e-12);
    EXPECT_NEAR(g.step_length, 0.715, 1e-12);
    EXPECT_NEAR(g.step_width, 0.1, 1e-12);
    EXPECT_TRUE(g.kinetics_measured);
  }
  EXPECT_GE(stance.size(), complete.size());
}

// The verdicts: regular 1.1-s strides (stance 60 %) are plausible; a missed strike (2.2 s, once
// three are known) is unlike the others, a spurious one (0.3 s) too short, a stance of 90 %
// not a walking stride's; an implausible stride makes no cycle.
TEST(GaitCycles, StridesThatAreNoWalkingStridesAreJudgedSo) {
  GaitCycles cycles;
  // Right strikes (the foot off at 60 % of each stride, or `stance` of it).
  struct Stride { double strike, duration, stance; };
  const std::vector<Stride> strides = {{0.3, 1.1, 0.6}, {1.4, 1.1, 0.6}, {2.5, 1.1, 0.6}, {3.6, 1.1, 0.6},
                                       {4.7, 2.2, 0.6}, {6.9, 0.3, 0.6}, {7.2, 1.1, 0.9}, {8.3, 1.1, 0.6},
                                       {9.4, 1.1, 0.6}};
  std::vector<GaitEvent> all;
  for (const Stride& st : strides) {
    all.push_back({0, GaitEventKind::kFootStrike, GaitEventSource::kPlate, st.strike});
    all.push_back({0, GaitEventKind::kFootOff, GaitEventSource::kPlate, st.strike + st.stance * st.duration});
  }
  all.push_back({0, GaitEventKind::kFootStrike, GaitEventSource::kPlate, 10.5});
  Eigen::VectorXd clinical = Eigen::VectorXd::Zero(kClinicalCount);
  std::vector<std::string> verdicts;
  std::vector<bool> cycle_made;
  double last_cycle_strike = NAN;
  for (int i = 0; i < 1100; ++i) {
    const double t = i / 100.0, tp = (i - 1) / 100.0;
    std::vector<GaitEvent> events;
    for (const GaitEvent& e : all)
      if (e.time > tp && e.time <= t) events.push_back(e);
    CycleFrame f;
    f.time = t;
    f.clinical = &clinical;
    f.velocity = Eigen::Vector3d(1.2, 0, 0);
    const int n = cycles.Step(f, events.data(), static_cast<int>(events.size()));
    for (int j = 0; j < n; ++j)
      if (cycles.strides()[j].complete) {
        const GaitStride& g = cycles.strides()[j];
        verdicts.push_back(g.implausible ? g.implausible : "");
        cycle_made.push_back(cycles.last_cycle(0).valid && cycles.last_cycle(0).stride.strike == g.strike &&
                             g.strike != last_cycle_strike);
        if (cycle_made.back()) last_cycle_strike = g.strike;
      }
  }
  const std::vector<std::string> want = {"", "", "", "", "unlike the others", "duration", "stance", "", ""};
  EXPECT_EQ(verdicts, want);
  for (size_t i = 0; i < verdicts.size() && i < cycle_made.size(); ++i)
    EXPECT_EQ(cycle_made[i], verdicts[i].empty()) << "stride " << i;
}

}  // namespace
}  // namespace myolive::biomech
