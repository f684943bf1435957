#include "server/biomech/gait_cycles.h"

#include <algorithm>

namespace myolive::biomech {

void NormalizeCycle(const double* t, const double* y, int n, double t0, double t1, double* out) {
  int j = 0;
  for (int k = 0; k < kCyclePoints; ++k) {
    const double at = t0 + (t1 - t0) * k / (kCyclePoints - 1);
    while (j + 1 < n && t[j + 1] < at) ++j;
    if (n < 2 || at < t[0] || at > t[n - 1]) {
      out[k] = n == 1 && at == t[0] ? y[0] : NAN;
      continue;
    }
    const double u = t[j + 1] > t[j] ? (at - t[j]) / (t[j + 1] - t[j]) : 0;
    out[k] = y[j] + std::clamp(u, 0.0, 1.0) * (y[j + 1] - y[j]);
  }
}

GaitCycles::GaitCycles(const StrideCriteria& criteria) : criteria_(criteria) { Reset(); }

void GaitCycles::Reset() {
  for (Side& sd : side_) {
    sd.in_stride = sd.in_stance = false;
    sd.strike = sd.foot_off = sd.last_strike = NAN;
    sd.n = sd.n_stance = 0;
    sd.num_recent = 0;
  }
  for (Cycle& c : cycle_) c.valid = false;
  count_ = 0;
  both_down_since_ = NAN;
}

void GaitCycles::Emit(const GaitStride& g) {
  if (count_ < static_cast<int>(out_.size())) out_[count_++] = g;
}

namespace {

// The largest finite value of variable `var` over the samples at times in [t0, t1] (NaN: none).
double MaxOver(const Eigen::MatrixXd& v, int var, const double* t, int n, double t0, double t1) {
  double m = NAN;
  for (int i = 0; i < n; ++i)
    if (t[i] >= t0 && t[i] <= t1 && std::isfinite(v(i, var)) && !(v(i, var) <= m)) m = v(i, var);
  return m;
}

}  // namespace

const char* GaitCycles::Judge(Side& sd, const GaitStride& g) const {
  const StrideCriteria& c = criteria_;
  if (!g.complete) return g.stance_time < c.min_stance || g.stance_time > c.max_stance ? "stance" : nullptr;
  if (g.stride_time < c.min_stride || g.stride_time > c.max_stride) return "duration";
  if (g.stance_pct < c.min_stance_pct || g.stance_pct > c.max_stance_pct) return "stance";
  const int n = std::min(sd.num_recent, static_cast<int>(sd.recent.size()));
  if (n >= c.median_after) {
    std::array<double, 5> d = sd.recent;
    std::nth_element(d.begin(), d.begin() + n / 2, d.begin() + n);
    double median = d[n / 2];
    if (n % 2 == 0) median = 0.5 * (median + *std::max_element(d.begin(), d.begin() + n / 2));
    if (std::abs(g.stride_time / median - 1) > c.median_tolerance) return "unlike the others";
  }
  sd.recent[sd.num_recent++ % sd.recent.size()] = g.stride_time;
  return nullptr;
}

void GaitCycles::StanceDone(int s, const CycleFrame& in, double foot_off, bool on_plate) {
  Side& sd = side_[s];
  sd.in_stance = false;
  sd.foot_off = foot_off;
  sd.off_on_plate = on_plate;
  if (!sd.in_stride) return;
  // A kinematic foot off comes after its time: the stance's samples are those up to it.
  sd.n_stance = static_cast<int>(std::upper_bound(sd.t.begin(), sd.t.begin() + sd.n, foot_off) - sd.t.begin());
  GaitStride& g = sd.stride;
  g = GaitStride{};
  g.side = s, g.strike = sd.strike, g.foot_off = foot_off;
  g.stance_time = foot_off - sd.strike;
  g.kinetics_measured = sd.strike_on_plate && on_plate && !sd.load_shared;
  g.not_attributable = sd.load_shared;
  const int n = sd.n_stance;
  const double* t = sd.t.data();
  const double mid = sd.strike + 0.5 * g.stance_time;
  if (g.kinetics_measured && n >= 4) {
    g.kam_first = MaxOver(sd.values, kKneeMoment + 1, t, n, sd.strike, mid);
    g.kam_second = MaxOver(sd.values, kKneeMoment + 1, t, n, mid, foot_off);
    g.knee_extensor_moment = MaxOver(sd.values, kKneeMoment, t, n, sd.strike, foot_off);
    g.ankle_plantarflexor_moment = MaxOver(sd.values, kAnkleMoment, t, n, sd.strike, foot_off);
    g.ankle_power = MaxOver(sd.values, kAnklePower, t, n, sd.strike, foot_off);
    if (std::isfinite(in.body_weight) && in.body_weight > 0) {
      double rate = NAN;
      for (int i = 1; i < n && sd.t[i] <= sd.strike + 0.2 * g.stance_time; ++i)
        if (sd.t[i - 1] >= sd.strike && sd.t[i] > sd.t[i - 1]) {
          const double r = (sd.load[i] - sd.load[i - 1]) / (sd.t[i] - sd.t[i - 1]) / in.body_weight;
          if (std::isfinite(r) && !(r <= rate)) rate = r;
        }
      g.loading_rate = rate;
    }
  }
  double hip_min = NAN;
  for (int i = 0; i < n; ++i)
    if (t[i] >= mid && std::isfinite(sd.values(i, kHipAngles)) && !(sd.values(i, kHipAngles) >= hip_min))
      hip_min = sd.values(i, kHipAngles);
  g.hip_extension = -hip_min;
  g.implausible = Judge(sd, g);
  Emit(g);
}

void GaitCycles::StrideDone(int s, const CycleFrame& in, double next_strike, bool on_plate) {
  Side& sd = side_[s];
  const Side& other = side_[1 - s];
  // Samples up to the strike belong to this stride (a kinematic strike comes after its time).
  const int end = static_cast<int>(std::upper_bound(sd.t.begin(), sd.t.begin() + sd.n, next_strike) - sd.t.begin());
  const bool whole = sd.in_stride && std::isfinite(sd.foot_off) && sd.foot_off > sd.strike && end >= 4;
  if (whole) {
    GaitStride& g = sd.stride;
    g.complete = true;
    g.next_strike = next_strike;
    g.stride_time = next_strike - sd.strike;
    g.stance_pct = 100 * (sd.foot_off - sd.strike) / g.stride_time;
    g.swing_pct = 100 - g.stance_pct;
    g.double_support_pct = 100 * sd.ds_time / g.stride_time;
    if (std::isfinite(other.last_strike) && other.last_strike > sd.strike) {
      g.step_time = next_strike - other.last_strike;
      g.cadence = 60 / g.step_time;
    }
    // Along the stride's mean direction of travel: the heel's rest positions (this stride's
    // first and the next), the other heel's rest position in its stance between; the speed the
    // centre of mass's mean over the stride (no event timing in it).
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    int nv = 0;
    for (int i = 0; i < end; ++i)
      if (sd.t[i] >= sd.strike && sd.velocity[i].allFinite()) v += sd.velocity[i], ++nv;
    if (nv > 0 && v.norm() > 0) {
      v /= nv;
      const Eigen::Vector2d u = v.normalized(), across(-u.y(), u.x());
      g.stride_length = (in.heel[s] - sd.heel_at_strike).head<2>().dot(u);
      g.speed = v.norm();
      if (std::isfinite(other.last_strike) && other.last_strike > sd.strike) {
        const Eigen::Vector2d apart = (in.heel[s] - other.heel_at_strike).head<2>();
        g.step_length = apart.dot(u);
        g.step_width = std::abs(apart.dot(across));
      }
    }
    g.knee_flexion_swing = MaxOver(sd.values, kKneeAngles, sd.t.data(), end, sd.foot_off, next_strike);
    g.implausible = Judge(sd, g);
    Emit(g);
  }
  if (whole && !sd.stride.implausible) {
    // The cycle, normalised.
    Cycle& c = cycle_[s];
    for (int r = 0; r < kClinicalPerSide; ++r) {
      const int upto = std::min(end + 1, sd.n);  // one sample past the strike to interpolate to it
      double out[kCyclePoints];
      NormalizeCycle(sd.t.data(), sd.values.col(r).data(), upto, sd.strike, next_strike, out);
      for (int k = 0; k < kCyclePoints; ++k) c.curves(r, k) = out[k];
    }
    c.stride = sd.stride;
    c.valid = true;
  }
  // The next stride.
  sd.in_stride = sd.in_stance = true;
  sd.last_strike = sd.strike = next_strike;
  sd.strike_on_plate = on_plate;
  sd.load_shared = false;
  sd.foot_off = NAN;
  sd.heel_at_strike = in.heel[s];
  // The samples from the last one before the strike on start the new stride.
  const int keep_from = std::max(0, end - 1);
  const int kept = sd.n - keep_from;  // (buffered also before a first stride: its strike comes late)
  for (int i = 0; i < kept; ++i) {
    sd.t[i] = sd.t[keep_from + i], sd.load[i] = sd.load[keep_from + i], sd.velocity[i] = sd.velocity[keep_from + i];
    sd.values.row(i) = sd.values.row(keep_from + i);
  }
  sd.n = kept;
  sd.n_stance = 0;
  sd.ds_time = 0;
}

int GaitCycles::Step(const CycleFrame& in, const GaitEvent* events, int num_events) {
  count_ = 0;
  for (int i = 0; i < num_events; ++i) {
    const GaitEvent& e = events[i];
    const int s = e.side;
    const bool plate = e.source == GaitEventSource::kPlate;
    if (e.kind == GaitEventKind::kFootStrike) {
      StrideDone(s, in, e.time, plate);
      if (side_[1 - s].in_stance) both_down_since_ = e.time;
    } else {
      if (std::isfinite(both_down_since_)) {
        for (Side& sd : side_)
          if (sd.in_stride) sd.ds_time += e.time - both_down_since_;
        both_down_since_ = NAN;
      }
      StanceDone(s, in, e.time, plate);
    }
  }
  // This frame's values into each side's buffer: a running stride's, else the frames a first
  // stride may begin in (a kinematic strike is reported after its time).
  for (int s = 0; s < 2; ++s) {
    Side& sd = side_[s];
    if (sd.n == kMaxStrideFrames) {  // too long for a stride: the last half kept
      sd.in_stride = false;
      const int half = kMaxStrideFrames / 2;
      std::copy(sd.t.begin() + half, sd.t.end(), sd.t.begin());
      std::copy(sd.load.begin() + half, sd.load.end(), sd.load.begin());
      std::copy(sd.velocity.begin() + half, sd.velocity.end(), sd.velocity.begin());
      sd.values.topRows(half) = sd.values.bottomRows(half);  // (apart: no aliasing)
      sd.n = half;
    }
    sd.t[sd.n] = in.time;
    sd.load[sd.n] = in.vertical_load[s];
    if (sd.in_stance && in.load_shared) sd.load_shared = true;
    sd.velocity[sd.n] = in.velocity.head<2>();
    for (int r = 0; r < kClinicalPerSide; ++r)
      sd.values(sd.n, r) = in.clinical ? (*in.clinical)[s * kClinicalPerSide + r] : NAN;
    ++sd.n;
  }
  return count_;
}

}  // namespace myolive::biomech
