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

void GaitEventDetector::KinematicCandidate(int s, const GaitFrame& in) {
  Side& sd = side_[s];
  const Eigen::Vector2d v = travel_;
  const double speed = v.norm();
  const double prev_t = sd.prev_t;
  sd.prev_t = in.time;
  if (!(speed >= opt_.min_speed)) {  // standing (or no estimate): start afresh, either event next
    sd.prev_d[0] = sd.prev_d[1] = sd.ext_d = NAN;
    sd.any_event = false;
    return;
  }
  const Eigen::Vector2d u = v / speed;
  const double d_now[2] = {(in.heel[s] - in.pelvis).head<2>().dot(u), (in.toe[s] - in.pelvis).head<2>().dot(u)};
  const double prev[2] = {sd.prev_d[0], sd.prev_d[1]};
  sd.prev_d[0] = d_now[0], sd.prev_d[1] = d_now[1];
  const int point = sd.seek_max ? 0 : 1;  // the heel's maximum, then the toe's minimum
  const double d = d_now[point];
  if (!std::isfinite(d)) return;
  const double sign = sd.seek_max ? 1.0 : -1.0;  // seek the maximum of sign · d
  if (!std::isfinite(sd.ext_d) || sign * d > sign * sd.ext_d) {
    sd.ext_d = d, sd.ext_t = in.time, sd.before_d = prev[point], sd.after_d = NAN;
    sd.dt = in.time - prev_t;
    return;
  }
  if (!std::isfinite(sd.after_d)) sd.after_d = d;
  if (sign * d > sign * sd.ext_d - opt_.hysteresis_m) return;
  Extreme(s, in.time, d_now, prev, prev_t);
}

// The extreme sought is behind: an event unless it is where the search began (d only fell
// from there), its time refined by the parabola through the samples about it. Then the other
// extreme, on the other point (d_now, prev: this and the last frame's d of heel and toe).
void GaitEventDetector::Extreme(int s, double now, const double* d_now, const double* prev, double prev_t) {
  Side& sd = side_[s];
  const double sign = sd.seek_max ? 1.0 : -1.0;
  const double a = sd.before_d, b = sd.ext_d, c = sd.after_d;
  const bool extreme = std::isfinite(a) && sign * a < sign * b;
  double t = sd.ext_t;
  if (extreme && std::isfinite(c) && a - 2 * b + c != 0 && sd.dt > 0)
    t += std::clamp(0.5 * (a - c) / (a - 2 * b + c), -0.5, 0.5) * sd.dt;
  const GaitEventKind kind = sd.seek_max ? GaitEventKind::kFootStrike : GaitEventKind::kFootOff;
  sd.seek_max = !sd.seek_max;
  const int next = sd.seek_max ? 0 : 1;
  sd.ext_d = d_now[next], sd.ext_t = now, sd.before_d = prev[next], sd.after_d = NAN, sd.dt = now - prev_t;
  if (!extreme || sd.loaded) return;
  if (sd.refining) Refine(s, INFINITY);  // the last one's search is over in all but name
  // Zeni's extreme; its time refined (strikes) in Refine.
  sd.refining = true;
  sd.zeni_kind = kind, sd.zeni_t = t;
}

// A strike's time: where the foot's speed ratio r (to the walking speed) falls below
// rest_strike nearest Zeni's time — from the first sample at or after it, forwards while the
// foot still moves, else backwards; Zeni's time where no ratio is known (walking backwards) or
// the crossing is over max_shift_s from it. False while a forward search has not yet found it.
bool GaitEventDetector::StrikeTime(const Side& sd, double* t) const {
  const double level = opt_.rest_strike;
  const int n = sd.hist_n;
  auto at = [&](int k) { return (sd.hist_end - n + k + Side::kHistory) % Side::kHistory; };  // k-th oldest
  auto rests = [&](int k) { return sd.hist_r[at(k)] < level; };
  auto cross = [&](int k) {  // between samples k − 1 and k
    const double r0 = sd.hist_r[at(k - 1)], r1 = sd.hist_r[at(k)], t0 = sd.hist_t[at(k - 1)], t1 = sd.hist_t[at(k)];
    return r1 != r0 ? t0 + (t1 - t0) * std::clamp((level - r0) / (r1 - r0), 0.0, 1.0) : t1;
  };
  *t = sd.zeni_t;
  if (sd.zeni_kind != GaitEventKind::kFootStrike) return true;
  int j = 0;
  while (j < n && sd.hist_t[at(j)] < sd.zeni_t) ++j;
  if (j == n) return false;
  if (!std::isfinite(sd.hist_r[at(j)])) return true;
  if (!rests(j)) {
    for (int k = j + 1; k < n; ++k) {
      if (sd.hist_t[at(k)] > sd.zeni_t + opt_.max_shift_s || !std::isfinite(sd.hist_r[at(k)])) return true;
      if (rests(k)) return *t = cross(k), true;
    }
    return false;
  }
  for (int k = j; k > 0 && sd.hist_t[at(k - 1)] >= sd.zeni_t - opt_.max_shift_s; --k)
    if (!rests(k - 1) && std::isfinite(sd.hist_r[at(k - 1)])) return *t = cross(k), true;
  return true;
}

void GaitEventDetector::Refine(int s, double now) {
  Side& sd = side_[s];
  if (!sd.refining) return;
  double t;
  if (!StrikeTime(sd, &t) && now < sd.zeni_t + opt_.max_shift_s) return;
  sd.refining = false;
  const GaitEventKind kind = sd.zeni_kind;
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
    // A toe's minimum the take ended too soon after to confirm: the toe rose from it by a
    // quarter of the hysteresis (the last frame) — the foot off and away.
    Side& sd = side_[s];
    const double d[2] = {sd.prev_d[0], sd.prev_d[1]};
    if (!sd.seek_max && std::isfinite(sd.ext_d) && d[1] > sd.ext_d + 0.25 * opt_.hysteresis_m)
      Extreme(s, sd.prev_t, d, d, sd.prev_t);
    Refine(s, INFINITY);
    Confirm(s, INFINITY);
  }
  std::sort(out_.begin(), out_.begin() + count_, [](const GaitEvent& a, const GaitEvent& b) { return a.time < b.time; });
  return count_;
}

int GaitEventDetector::Step(const GaitFrame& in) {
  count_ = 0;
  const Eigen::Vector2d v = in.velocity.head<2>();
  const double speed = v.norm();
  // The direction of travel: the pelvis's velocity averaged over travel_tau_s (a slow walk's
  // velocity turns with its noise).
  if (!travel_.allFinite() || !(in.time > last_time_) || travel_.isZero()) {
    travel_ = v;  // (a tracker's first frame has no velocity yet: exactly zero)
  } else if (v.allFinite()) {
    const double dt = in.time - last_time_;
    travel_ += dt / (opt_.travel_tau_s + dt) * (v - travel_);
  }
  last_time_ = in.time;
  // Forwards: the pelvis faces the direction of travel.
  const bool forwards = speed > 0 && in.facing.head<2>().dot(v) > 0;
  for (int s = 0; s < 2; ++s) {
    Side& sd = side_[s];
    sd.hist_t[sd.hist_end] = in.time;
    sd.hist_r[sd.hist_end] = forwards ? in.foot_speed[s] / speed : NAN;
    sd.hist_end = (sd.hist_end + 1) % Side::kHistory;
    sd.hist_n = std::min(sd.hist_n + 1, Side::kHistory);
    PlateEvents(s, in);
    KinematicCandidate(s, in);
    Refine(s, in.time);
    Confirm(s, in.time);
  }
  std::sort(out_.begin(), out_.begin() + count_, [](const GaitEvent& a, const GaitEvent& b) { return a.time < b.time; });
  return count_;
}

}  // namespace myolive::biomech
