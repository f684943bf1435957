#include "server/biomech/gait_events.h"

#include <algorithm>

namespace myolive::biomech {

namespace {

int KindIndex(GaitEventKind k) { return k == GaitEventKind::kFootStrike ? 0 : 1; }

// The time of the level's crossing between (t0, a) and (t1, b), linearly.
double Crossing(double t0, double a, double t1, double b, double level) {
  if (!std::isfinite(a) || a == b) return t1;
  return t0 + (t1 - t0) * std::clamp((level - a) / (b - a), 0.0, 1.0);
}

}  // namespace

const char* ToString(GaitEventKind k) { return k == GaitEventKind::kFootStrike ? "Foot Strike" : "Foot Off"; }
const char* ToString(GaitEventSource s) { return s == GaitEventSource::kPlate ? "plate" : "kinematic"; }

GaitEventDetector::GaitEventDetector(const GaitEventOptions& options) : opt_(options) {}

void GaitEventDetector::Reset() {
  side_ = {};
  count_ = 0;
  travel_ = Eigen::Vector2d::Constant(NAN), last_time_ = NAN;
}

void GaitEventDetector::Emit(const GaitEvent& e) {
  Side& sd = side_[e.side];
  const bool strike = e.kind == GaitEventKind::kFootStrike;
  if (sd.any_event && sd.in_stance == strike) return;  // out of turn
  sd.any_event = true;
  sd.in_stance = strike;
  if (count_ < static_cast<int>(out_.size())) out_[count_++] = e;
}

void GaitEventDetector::PlateEvents(int s, const GaitFrame& in) {
  Side& sd = side_[s];
  const double load = in.plate_load[s];
  const double last = sd.last_load, t0 = sd.prev_t;
  sd.last_load = load;
  if (!std::isfinite(load)) {  // not measured (now): the kinematic events take over
    sd.loaded = false;
    return;
  }
  if (!std::isfinite(last)) {  // the first measured frame: a state, no crossing seen
    sd.loaded = load > opt_.strike_n;
    return;
  }
  GaitEvent e;
  e.side = s, e.source = GaitEventSource::kPlate;
  if (!sd.loaded && load > opt_.strike_n) {
    sd.loaded = true;
    e.kind = GaitEventKind::kFootStrike;
  } else if (sd.loaded && load < opt_.off_n) {
    sd.loaded = false;
    e.kind = GaitEventKind::kFootOff;
  } else {
    return;
  }
  // The thresholds decide that the foot is loaded or not; when: the crossing of strike_n.
  e.time = Crossing(t0, last, in.time, load, opt_.strike_n);
  sd.last_plate_time[KindIndex(e.kind)] = e.time;
  if (sd.pending && sd.candidate.kind == e.kind) sd.pending = false;  // superseded
  Emit(e);
}

// The foot's state by its speed (the header): a swing held for swing_hold_s begins with a foot
// off where the speed last rose through the off level; a strike where it fell through the strike
// level, at least min_swing_s after the off, held below 1.25 × that level for rest_hold_s.
void GaitEventDetector::SpeedEvents(int s, double now) {
  Side& sd = side_[s];
  const int n = sd.hist_n;
  const int last = (sd.hist_end - 1 + Side::kHistory) % Side::kHistory;
  const double v = sd.hist_v[last], level = StrikeLevel(sd.hist_walk[last]);
  if (!(v > opt_.swing_speed)) sd.fast_since = NAN;
  else if (!std::isfinite(sd.fast_since)) sd.fast_since = now;
  const bool swinging = now - sd.fast_since >= opt_.swing_hold_s - 1e-9;
  if (sd.moving < 0) {  // (a take may begin in a swing; a tracker's first frame has no velocity)
    sd.moving = v > opt_.swing_speed ? 1 : v > 0 && v < level ? 0 : -1;
  } else if (sd.moving == 0 && swinging) {
    SwingBegins(s);
  } else if (sd.moving == 1 && n > 1) {
    if (v < level && !std::isfinite(sd.slow_since) && !(now - sd.off_time < opt_.min_swing_s)) {
      const int prev = (last - 1 + Side::kHistory) % Side::kHistory;
      sd.slow_since = Crossing(sd.hist_t[prev], sd.hist_v[prev] - StrikeLevel(sd.hist_walk[prev]), now, v - level, 0);
    }
    if (v > 1.25 * level) sd.slow_since = NAN;  // a slow swing, still moving
    if (now - sd.slow_since >= opt_.rest_hold_s - 1e-9) {
      sd.moving = 0;
      Candidate(s, GaitEventKind::kFootStrike, sd.slow_since);
      sd.slow_since = NAN;
    }
  }
}

// The foot off of a swing found (or a take ended in one): where the foot's speed last rose
// through the off level (where it began to move faster than swing_speed if the history holds
// no rest).
void GaitEventDetector::SwingBegins(int s) {
  Side& sd = side_[s];
  sd.moving = 1;
  sd.off_time = sd.fast_since;
  const int n = sd.hist_n;
  auto at = [&](int k) { return (sd.hist_end - n + k + Side::kHistory) % Side::kHistory; };  // k-th oldest
  auto below = [&](int k) { return sd.hist_v[at(k)] - OffLevel(sd.hist_walk[at(k)]); };  // at sample k
  for (int k = n - 1; k > 0; --k)
    if (below(k - 1) < 0) {
      sd.off_time = Crossing(sd.hist_t[at(k - 1)], below(k - 1), sd.hist_t[at(k)], below(k), 0);
      break;
    }
  Candidate(s, GaitEventKind::kFootOff, sd.off_time);
}

void GaitEventDetector::Candidate(int s, GaitEventKind kind, double t) {
  Side& sd = side_[s];
  if (sd.loaded || std::abs(t - sd.last_plate_time[KindIndex(kind)]) < opt_.confirm_s) return;
  if (sd.pending) Emit(sd.candidate);  // the last one's window is over in all but name
  sd.pending = true;
  sd.candidate = {s, kind, GaitEventSource::kKinematic, t};
}

void GaitEventDetector::Confirm(int s, double now) {
  Side& sd = side_[s];
  if (!sd.pending || now - sd.candidate.time < opt_.confirm_s) return;
  sd.pending = false;
  if (sd.loaded) return;  // a plate carries the foot: its events stand
  Emit(sd.candidate);
}

int GaitEventDetector::Flush() {
  count_ = 0;
  for (int s = 0; s < 2; ++s) {
    Side& sd = side_[s];
    if (sd.moving == 0 && std::isfinite(sd.fast_since)) SwingBegins(s);  // the take ended in it
    Confirm(s, INFINITY);
  }
  std::sort(out_.begin(), out_.begin() + count_, [](const GaitEvent& a, const GaitEvent& b) { return a.time < b.time; });
  return count_;
}

int GaitEventDetector::Step(const GaitFrame& in) {
  count_ = 0;
  const Eigen::Vector2d v = in.velocity.head<2>();
  // The walking speed: the pelvis's horizontal velocity averaged over travel_tau_s.
  if (!travel_.allFinite() || !(in.time > last_time_) || travel_.isZero()) {
    travel_ = v;  // (a tracker's first frame has no velocity yet: exactly zero)
  } else if (v.allFinite()) {
    const double dt = in.time - last_time_;
    travel_ += dt / (opt_.travel_tau_s + dt) * (v - travel_);
  }
  last_time_ = in.time;
  for (int s = 0; s < 2; ++s) {
    Side& sd = side_[s];
    PlateEvents(s, in);
    sd.prev_t = in.time;
    if (std::isfinite(in.foot_speed[s])) {
      sd.hist_t[sd.hist_end] = in.time;
      sd.hist_v[sd.hist_end] = in.foot_speed[s];
      sd.hist_walk[sd.hist_end] = travel_.allFinite() ? travel_.norm() : 0;
      sd.hist_end = (sd.hist_end + 1) % Side::kHistory;
      sd.hist_n = std::min(sd.hist_n + 1, Side::kHistory);
      SpeedEvents(s, in.time);
    }
    Confirm(s, in.time);
  }
  std::sort(out_.begin(), out_.begin() + count_, [](const GaitEvent& a, const GaitEvent& b) { return a.time < b.time; });
  return count_;
}

}  // namespace myolive::biomech
