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

// The kinematic events at the extremes of the foot's distance ahead of the pelvis: a sinusoid's
// maxima (strikes, the heel) and minima (offs, the toe), refined between frames by a parabola.
TEST(GaitEvents, KinematicEventsAtTheExtremesAheadOfThePelvis) {
  GaitEventDetector d;
  const double w = 2 * M_PI / 1.1, phase = 0.37;
  const auto ev = Detect(&d, 0, 6, 100, [&](GaitFrame* f) {
    const double x = 1.2 * f->time;
    f->pelvis = Eigen::Vector3d(x, 0, 0.9);
    for (int s = 0; s < 2; ++s) {
      const double dx = 0.3 * std::sin(w * f->time + phase + M_PI * s);
      f->heel[s] = Eigen::Vector3d(x + dx, 0.1, 0.05);
      f->toe[s] = Eigen::Vector3d(x + dx + 0.2, 0.1, 0.05);
    }
  });
  int strikes = 0, offs = 0;
  for (const GaitEvent& e : ev) {
    EXPECT_EQ(e.source, GaitEventSource::kKinematic);
    // sin(w t + phase + π s) = ±1 at the extremes.
    const double arg = w * e.time + phase + M_PI * e.side;
    const double want = e.kind == GaitEventKind::kFootStrike ? M_PI / 2 : -M_PI / 2;
    EXPECT_NEAR(std::remainder(arg - want, 2 * M_PI) / w, 0, 2e-4) << e.time;
    (e.kind == GaitEventKind::kFootStrike ? strikes : offs)++;
  }
  // 6 s of 1.1-s cycles: 5 or 6 of each per side, alternating.
  EXPECT_GE(strikes, 10);
  EXPECT_GE(offs, 10);
  for (int s = 0; s < 2; ++s) {
    GaitEventKind last = GaitEventKind::kFootOff;
    bool first = true;
    for (const GaitEvent& e : ev)
      if (e.side == s) {
        if (!first) {
          EXPECT_NE(e.kind, last);
        }
        last = e.kind, first = false;
      }
  }
}

// A plate event supersedes the kinematic one of the same stance; none kinematic while a plate
// carries the foot.
TEST(GaitEvents, PlateEventsSupersedeKinematicOnes) {
  GaitEventDetector d;
  const double w = 2 * M_PI / 1.1;
  auto dx = [&](double t) { return 0.3 * std::sin(w * t); };  // maximum at 0.275 s, minimum at 0.825 s
  const auto ev = Detect(&d, 0, 1.05, 100, [&](GaitFrame* f) {
    const double t = f->time, x = 1.2 * t;
    f->pelvis = Eigen::Vector3d(x, 0, 0.9);
    f->heel[0] = f->toe[0] = Eigen::Vector3d(x + dx(t), 0.1, 0.05);
    f->heel[1] = f->toe[1] = Eigen::Vector3d(x - dx(t), -0.1, 0.05);
    f->plate_load = {t > 0.285 && t < 0.815 ? 600.0 : 0.0, 0.0};  // the right foot on a plate
  });
  std::vector<GaitEvent> right;
  for (const GaitEvent& e : ev)
    if (e.side == 0) right.push_back(e);
  ASSERT_EQ(right.size(), 2u);
  EXPECT_EQ(right[0].source, GaitEventSource::kPlate);
  EXPECT_EQ(right[0].kind, GaitEventKind::kFootStrike);
  EXPECT_NEAR(right[0].time, 0.285, 0.006);
  EXPECT_EQ(right[1].source, GaitEventSource::kPlate);
  EXPECT_EQ(right[1].kind, GaitEventKind::kFootOff);
  EXPECT_NEAR(right[1].time, 0.815, 0.006);
}

// Zeni's extremes come where the foot moves as fast as the pelvis; a strike is where the
// foot's speed falls below its fraction of the walking speed. A foot that rests through the
// stance and swings with the velocity profile (D/T)(1 − cos 2πτ/T) over its swing of T s: its
// speed is c at τ = T/2π · acos(1 − cT/D) before the swing ends (the strike); the foot off is
// Zeni's, where the foot moves as fast as the pelvis (c = v) after the swing starts. Walking
// backwards (the pelvis facing away from the travel) the strikes are Zeni's too.
TEST(GaitEvents, KinematicStrikesWhereTheFootsSpeedFallsBelowItsThreshold) {
  for (const bool backwards : {false, true}) {
  GaitEventOptions o;
  o.rest_strike = 0.2;
  GaitEventDetector d(o);
  const double v = 1.2, stride = 1.1, swing = 0.44, D = v * stride;  // m/s, s, s, m
  auto foot = [&](double t, int s, double* x, double* xd) {  // foot s's position and velocity
    const double begin = 0.3 + 0.5 * stride * s;               // its first swing's start
    const double k = std::floor((t - begin) / stride), tau = t - begin - k * stride;
    *x = D * k, *xd = 0;
    if (tau < swing) {
      *x += D / swing * (tau - swing / (2 * M_PI) * std::sin(2 * M_PI * tau / swing));
      *xd = D / swing * (1 - std::cos(2 * M_PI * tau / swing));
    } else {
      *x += D;
    }
  };
  const auto ev = Detect(&d, 0, 8, 100, [&](GaitFrame* f) {
    f->velocity = Eigen::Vector3d(v, 0, 0);
    f->facing = Eigen::Vector3d(backwards ? -1 : 1, 0, 0);
    f->pelvis = Eigen::Vector3d(v * f->time, 0, 0.9);
    for (int s = 0; s < 2; ++s) {
      double x, xd;
      foot(f->time, s, &x, &xd);
      f->heel[s] = Eigen::Vector3d(x, 0.1 - 0.2 * s, 0.05), f->toe[s] = f->heel[s] + Eigen::Vector3d(0.2, 0, 0);
      f->foot_speed[s] = std::abs(xd);
    }
  });
  const double at = swing / (2 * M_PI) * std::acos(1 - 0.2 * v * swing / D);      // 28 ms
  const double zeni = swing / (2 * M_PI) * std::acos(1 - v * swing / D);          // 65 ms
  ASSERT_GT(zeni - at, 0.03);
  int strikes = 0, offs = 0;
  for (const GaitEvent& e : ev) {
    EXPECT_EQ(e.source, GaitEventSource::kKinematic);
    const double begin = 0.3 + 0.5 * stride * e.side;
    const double tau = std::fmod(e.time - begin + 10 * stride, stride);  // in the stride
    const double want = e.kind == GaitEventKind::kFootOff ? zeni : swing - (backwards ? zeni : at);
    EXPECT_NEAR(tau, want, 1.5e-3) << e.time << (e.kind == GaitEventKind::kFootOff ? " off" : " strike")
                                   << (backwards ? " backwards" : "");
    (e.kind == GaitEventKind::kFootStrike ? strikes : offs)++;
  }
  EXPECT_GE(strikes, 12);
  EXPECT_GE(offs, 12);
  }
}

TEST(GaitEvents, NoKinematicEventsStandingStill) {
  GaitEventDetector d;
  const auto ev = Detect(&d, 0, 3, 100, [&](GaitFrame* f) {
    f->velocity = Eigen::Vector3d(0.05, 0, 0);
    f->heel[0] = Eigen::Vector3d(0.1 * std::sin(5 * f->time), 0, 0);
  });
  EXPECT_TRUE(ev.empty());
}

// Walking slowly (0.3 m/s) with a velocity whose direction turns with noise (±0.15 m/s across
// it, frame to frame) and the feet still beside the pelvis: along the raw direction
// (travel_tau_s 0) d(t) swings by the feet's offsets and extremes are found; along the averaged
// direction of travel none.
TEST(GaitEvents, ANoisyDirectionOfTravelMakesNoEvents) {
  for (const double tau : {0.0, GaitEventOptions().travel_tau_s}) {
    GaitEventOptions o;
    o.travel_tau_s = tau;
    GaitEventDetector d(o);
    unsigned state = 12345;
    auto noise = [&] {  // uniform in [−1, 1], deterministic
      state = state * 1103515245u + 12345u;
      return ((state >> 8) & 0xffff) / 32767.5 - 1;
    };
    const auto ev = Detect(&d, 0, 10, 100, [&](GaitFrame* f) {
      f->velocity = Eigen::Vector3d(0.3, 0.15 * noise(), 0);
      f->pelvis = Eigen::Vector3d(0.3 * f->time, 0, 0.9);
      for (int s = 0; s < 2; ++s) {  // 10 cm to either side of the pelvis, the toes 20 cm ahead
        f->heel[s] = f->pelvis + Eigen::Vector3d(0, s == 0 ? -0.1 : 0.1, -0.85);
        f->toe[s] = f->heel[s] + Eigen::Vector3d(0.2, 0, 0);
      }
    });
    if (tau == 0) {
      EXPECT_GT(ev.size(), 10u) << "the raw direction";
    } else {
      EXPECT_TRUE(ev.empty()) << ev.size() << " events";
    }
  }
}

// A take that ends four frames after the toe's minimum (d has risen 8 mm, too little for the
// hysteresis): Flush gives that foot off, at the minimum; a strike still waiting for its
// confirmation window too.
TEST(GaitEvents, FlushGivesTheEventsATakeEndedTooSoonToConfirm) {
  GaitEventDetector d;
  const double w = 2 * M_PI / 1.1;
  auto dx = [&](double t) { return 0.3 * std::sin(w * t); };  // maxima at 0.275 + k·1.1, minima at 0.825 + k·1.1
  auto fill = [&](GaitFrame* f) {
    const double x = 1.2 * f->time;
    f->pelvis = Eigen::Vector3d(x, 0, 0.9);
    f->heel[0] = f->toe[0] = Eigen::Vector3d(x + dx(f->time), 0.1, 0.05);
    f->heel[1] = f->toe[1] = Eigen::Vector3d(x + 1.0, -0.1, 0.05);  // the left foot: no extremes
  };
  std::vector<GaitEvent> ev = Detect(&d, 0, 1.965, 100, fill);  // the minimum at 1.925 s
  for (const GaitEvent& e : ev) EXPECT_LT(e.time, 1.9);
  const int n = d.Flush();
  ASSERT_EQ(n, 1);
  EXPECT_EQ(d.events()[0].kind, GaitEventKind::kFootOff);
  EXPECT_EQ(d.events()[0].side, 0);
  EXPECT_NEAR(d.events()[0].time, 1.925, 0.003);
  // A strike 70 ms before the end: found, still in its 80-ms confirmation window; Flush gives it.
  GaitEventDetector d2;
  ev = Detect(&d2, 0, 1.445, 100, fill);  // the maximum at 1.375 s, confirmed by d at 1.44 s
  for (const GaitEvent& e : ev) EXPECT_LT(e.time, 1.3);
  ASSERT_EQ(d2.Flush(), 1);
  EXPECT_EQ(d2.events()[0].kind, GaitEventKind::kFootStrike);
  EXPECT_NEAR(d2.events()[0].time, 1.375, 0.003);
}

}  // namespace
}  // namespace myolive::biomech
