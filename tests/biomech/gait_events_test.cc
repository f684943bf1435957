#include "server/biomech/gait_events.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace myolive::biomech {
namespace {

// Runs the detector over frames at `rate` Hz from t0 to t1; `fill` sets each frame's input.
template <class Fill>
std::vector<GaitEvent> Detect(GaitEventDetector* d, double t0, double t1, double rate, Fill fill) {
  std::vector<GaitEvent> all;
  for (int i = 0; t0 + i / rate <= t1; ++i) {
    GaitFrame f;
    f.time = t0 + i / rate;
    f.velocity = Eigen::Vector3d(1.2, 0, 0);
    fill(&f);
    const int n = d->Step(f);
    all.insert(all.end(), d->events().begin(), d->events().begin() + n);
  }
  return all;
}

// A plate load rising and falling through the thresholds: both events where it crosses strike_n,
// interpolated between the frames; the foot off decided only once it is below off_n.
TEST(GaitEvents, PlateEventsAtTheThresholdCrossingWithHysteresis) {
  GaitEventDetector d;
  const double rise = 0.3, fall = 0.9;  // s
  auto load = [&](double t) {
    if (t < rise) return 0.0;
    if (t < rise + 0.05) return 2000 * (t - rise);  // 100 N after 50 ms
    if (t < fall) return 100.0 + 600 * std::sin(M_PI * (t - rise - 0.05) / (fall - rise - 0.05));
    return std::max(0.0, 100 - 2000 * (t - fall));
  };
  const auto ev = Detect(&d, 0, 1.2, 100, [&](GaitFrame* f) {
    f->plate_load = {load(f->time), 0.0};
    f->velocity.setZero();  // standing still: plates only
  });
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, GaitEventKind::kFootStrike);
  EXPECT_EQ(ev[0].source, GaitEventSource::kPlate);
  EXPECT_NEAR(ev[0].time, rise + 20.0 / 2000, 1e-9);  // 20 N, 10 ms after the rise
  EXPECT_EQ(ev[1].kind, GaitEventKind::kFootOff);
  EXPECT_NEAR(ev[1].time, fall + 80.0 / 2000, 1e-9);  // 100 N → 20 N, decided below 10 N
  EXPECT_EQ(ev[1].side, 0);
}

// A walk whose feet rest through the stance and swing with the speed profile
// (D/T)(1 − cos 2πτ/T) over a swing of T s (D the stride length): the speed c is reached at
// τ = T/2π · acos(1 − cT/D) after the swing begins and before it ends. The foot off where the
// speed rises through rest_off × the walking speed, the strike where it falls through
// rest_strike × it; each foot, right and left half a stride apart, alternating.
struct SwingWalk {
  double v = 1.2, stride = 1.1, swing = 0.44, D = v * stride;  // m/s, s, s, m
  double begin(int s) const { return 0.3 + 0.5 * stride * s; }  // the foot's first swing
  double Speed(double t, int s) const {
    const double tau = std::fmod(t - begin(s) + 10 * stride, stride);
    return t >= begin(s) && tau < swing ? D / swing * (1 - std::cos(2 * M_PI * tau / swing)) : 0.0;
  }
  double At(double c) const { return swing / (2 * M_PI) * std::acos(1 - c * swing / D); }
};

// A plate event supersedes the kinematic one of the same stance (within confirm_s); none
// kinematic while a plate carries the foot.
TEST(GaitEvents, PlateEventsSupersedeKinematicOnes) {
  GaitEventDetector d;
  const SwingWalk w;  // the right foot swings 0.3–0.74 s, then stands until 1.4 s
  const auto ev = Detect(&d, 0, 1.6, 100, [&](GaitFrame* f) {
    const double t = f->time;
    f->foot_speed = {w.Speed(t, 0) + 1e-3, w.Speed(t, 1) + 1e-3};
    f->plate_load = {t > 0.755 && t < 1.385 ? 600.0 : 0.0, 0.0};  // on a plate for that stance
  });
  std::vector<GaitEvent> right;
  for (const GaitEvent& e : ev)
    if (e.side == 0) right.push_back(e);
  ASSERT_EQ(right.size(), 3u);
  EXPECT_EQ(right[0].source, GaitEventSource::kKinematic);
  EXPECT_EQ(right[0].kind, GaitEventKind::kFootOff);
  EXPECT_EQ(right[1].source, GaitEventSource::kPlate);
  EXPECT_EQ(right[1].kind, GaitEventKind::kFootStrike);
  EXPECT_NEAR(right[1].time, 0.755, 0.006);
  EXPECT_EQ(right[2].source, GaitEventSource::kPlate);
  EXPECT_EQ(right[2].kind, GaitEventKind::kFootOff);
  EXPECT_NEAR(right[2].time, 1.385, 0.006);
}

TEST(GaitEvents, KinematicEventsWhereTheFootsSpeedCrossesItsLevels) {
  GaitEventDetector d;
  const SwingWalk w;
  const GaitEventOptions o;
  const auto ev = Detect(&d, 0, 8, 100, [&](GaitFrame* f) {
    f->velocity = Eigen::Vector3d(w.v, 0, 0);
    for (int s = 0; s < 2; ++s) f->foot_speed[s] = w.Speed(f->time, s) + 1e-3;  // (known: > 0)
  });
  const double off = w.At(o.rest_off * w.v), strike = w.swing - w.At(o.rest_strike * w.v);
  int strikes = 0, offs = 0;
  for (const GaitEvent& e : ev) {
    EXPECT_EQ(e.source, GaitEventSource::kKinematic);
    const double tau = std::fmod(e.time - w.begin(e.side) + 10 * w.stride, w.stride);  // in the stride
    const bool is_off = e.kind == GaitEventKind::kFootOff;
    // The crossings between frames, linearly: within a millisecond of the profile's.
    EXPECT_NEAR(tau, is_off ? off : strike, 1e-3) << e.time << (is_off ? " off" : " strike");
    (is_off ? offs : strikes)++;
  }
  EXPECT_GE(strikes, 12);
  EXPECT_GE(offs, 12);
  for (int s = 0; s < 2; ++s) {
    bool first = true;
    GaitEventKind last = GaitEventKind::kFootStrike;
    for (const GaitEvent& e : ev)
      if (e.side == s) {
        if (!first) {
          EXPECT_NE(e.kind, last) << e.time;
        }
        last = e.kind, first = false;
      }
  }
}

// From standing (walking speed zero: the floors hold) the first swing's off and strike; a slow
// swing whose speed dips below the strike level early (within min_swing_s) or briefly (less than
// rest_hold_s below 1.25 × it) makes no strike.
TEST(GaitEvents, FromStandingAndThroughASlowSwingsDips) {
  const GaitEventOptions o;
  for (const int dip : {0, 1, 2}) {
    GaitEventDetector d;
    auto speed = [&](double t) {  // a swing from 1.0 to 1.5 s peaking at 1 m/s
      if (t < 1.0 || t > 1.5) return 0.01;
      double v = 0.5 * (1 - std::cos(2 * M_PI * (t - 1.0) / 0.5)) + 0.01;
      if (dip == 1 && t > 1.17 && t < 1.21) v = 0.05;  // early: 80–120 ms after the off
      if (dip == 2 && t > 1.25 && t < 1.27) v = 0.05;  // late, 20 ms
      return v;
    };
    const auto ev = Detect(&d, 0, 2, 100, [&](GaitFrame* f) {
      f->velocity.setZero();
      f->foot_speed = {speed(f->time), 0.01};
    });
    ASSERT_EQ(ev.size(), 2u) << "dip " << dip;
    EXPECT_EQ(ev[0].kind, GaitEventKind::kFootOff);
    EXPECT_EQ(ev[1].kind, GaitEventKind::kFootStrike);
    // 0.5(1 − cos 4π τ) + 0.01 = c at τ = acos(1 − 2(c − 0.01))/4π.
    auto at = [](double c) { return std::acos(1 - 2 * (c - 0.01)) / (4 * M_PI); };
    EXPECT_NEAR(ev[0].time, 1.0 + at(o.off_floor), 2e-3);
    EXPECT_NEAR(ev[1].time, 1.5 - at(o.strike_floor), 2e-3);
  }
}

// A foot turning on the spot slides slower than swing_speed: no events.
TEST(GaitEvents, NoKinematicEventsStandingOrTurning) {
  GaitEventDetector d;
  const auto ev = Detect(&d, 0, 4, 100, [&](GaitFrame* f) {
    f->velocity = Eigen::Vector3d(0.05, 0, 0);
    f->foot_speed = {0.3 * std::abs(std::sin(1.5 * f->time)), 0.02};
  });
  EXPECT_TRUE(ev.empty());
}

// A take that ends 30 ms into a swing (faster than swing_speed, not yet for swing_hold_s):
// Flush gives its foot off; a strike still waiting for its confirmation window too.
TEST(GaitEvents, FlushGivesTheEventsATakeEndedTooSoonToConfirm) {
  const SwingWalk w;
  const GaitEventOptions o;
  auto fill = [&](GaitFrame* f) {
    f->velocity = Eigen::Vector3d(w.v, 0, 0);
    f->foot_speed = {w.Speed(f->time, 0) + 1e-3, 0.01};
  };
  // The right foot's second swing begins at 1.4 s; its speed passes swing_speed 57 ms later.
  const double off = 1.4 + w.At(o.rest_off * w.v), fast = 1.4 + w.At(o.swing_speed);
  GaitEventDetector d;
  std::vector<GaitEvent> ev = Detect(&d, 0, fast + 0.03, 100, fill);
  for (const GaitEvent& e : ev) EXPECT_LT(e.time, 1.3);
  ASSERT_EQ(d.Flush(), 1);
  EXPECT_EQ(d.events()[0].kind, GaitEventKind::kFootOff);
  EXPECT_EQ(d.events()[0].side, 0);
  EXPECT_NEAR(d.events()[0].time, off, 1e-3);
  // A strike 70 ms before the end: found, still in its 80-ms confirmation window; Flush gives it.
  const double strike = 0.3 + w.swing - w.At(o.rest_strike * w.v);
  GaitEventDetector d2;
  ev = Detect(&d2, 0, strike + 0.07, 100, fill);
  for (const GaitEvent& e : ev) EXPECT_LT(e.time, strike - 0.1);
  ASSERT_EQ(d2.Flush(), 1);
  EXPECT_EQ(d2.events()[0].kind, GaitEventKind::kFootStrike);
  EXPECT_NEAR(d2.events()[0].time, strike, 1e-3);
}

}  // namespace
}  // namespace myolive::biomech
