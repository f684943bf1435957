// Gait cycles from the gait events (gait_events.h) and the clinical variables (clinical.h): per
// stride the temporal-spatial metrics, the stance's kinetic and kinematic peaks, and every
// clinical variable normalised to 0–100 % of the cycle (foot strike to the next foot strike of
// the same side).
//
// A stride of side s runs from its foot strike FS to the next one FS′, its stance to the foot off
// FO between. Reported twice: at FO its stance part (the kinetic peaks, for per-step feedback),
// at FS′ the whole stride. Definitions (per side s, o the other side):
//   stride time FS′ − FS; step time FS′ − the last strike of o; cadence 60 / step time (steps/min);
//   stance % (FO − FS) / stride, swing % the rest; double support % the time both feet are down
//   within the stride; along the stride's mean direction of travel (the centre of mass's mean
//   velocity over it), stride length the distance s's heel travelled from its rest at FS to its rest at
//   FS′ (`heel`: a point at rest in early stance, sampled when the strike is reported), step
//   length s's heel at FS′ ahead of o's at o's last strike, step width their distance across it;
//   speed the centre of mass's mean horizontal speed over the stride.
//   Stance peaks over its samples (N·m/kg, W/kg, deg; the clinical variables, moments in the
//   distal segment's axes): the external knee adduction moment's (KneeMoment_Y) maxima in the
//   first and the second half of the stance, the knee's internal extensor moment (KneeMoment_X:
//   the external flexion moment) maximum, the ankle's plantarflexor moment (AnkleMoment_X) and
//   power (AnklePower_Z) maxima, the vertical reaction's loading rate (its steepest rise in the
//   first 20 % of the stance, body weights per second), hip extension in the second half of the
//   stance (−min HipAngles_X); in the swing the knee flexion maximum (KneeAngles_X).
// Kinetic peaks need the whole stance on plates (plate-detected strike and off): NaN otherwise.
// A stride longer than kMaxStrideFrames frames is dropped. Allocates nothing per frame.
//
// Each stride is judged plausible as a walking stride or not, and why (`implausible`): its
// duration within [min_stride, max_stride], its stance within [min_stance_pct, max_stance_pct]
// of it and, once `median_after` plausible strides of the side are known, its duration within
// ±median_tolerance of their median (an event missed or spurious, a turn, a stop). At foot off
// the stance part is judged by its stance time alone (within [min_stance, max_stance]). Every
// stride is reported; the plausible ones make the cycle curves (last_cycle) and the means a
// clinician reads.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "server/biomech/clinical.h"
#include "server/biomech/gait_events.h"

namespace myolive::biomech {

constexpr int kCyclePoints = 101;       // 0, 1, …, 100 % of the cycle
constexpr int kMaxStrideFrames = 512;   // 5 s at 100 Hz

struct GaitStride {
  int side = 0;
  bool complete = false;  // false: the stance part only (at foot off)
  double strike = 0, foot_off = 0, next_strike = NAN;  // s
  bool kinetics_measured = false;
  // At foot off.
  double stance_time = NAN;
  double kam_first = NAN, kam_second = NAN, knee_extensor_moment = NAN, ankle_plantarflexor_moment = NAN,
         ankle_power = NAN, loading_rate = NAN, hip_extension = NAN;
  // At the next strike.
  double stride_time = NAN, step_time = NAN, cadence = NAN, stance_pct = NAN, swing_pct = NAN,
         double_support_pct = NAN, stride_length = NAN, step_length = NAN, step_width = NAN, speed = NAN,
         knee_flexion_swing = NAN;
  // nullptr: plausible; else why not: "duration", "stance", "unlike the others".
  const char* implausible = nullptr;
  // A plate carried both feet during the stance (CycleFrame::load_shared).
  bool not_attributable = false;
};

struct StrideCriteria {
  double min_stride = 0.5, max_stride = 2.5;      // s
  double min_stance_pct = 45, max_stance_pct = 80;
  double min_stance = 0.25, max_stance = 2.0;     // s, for the stance part at foot off
  int median_after = 3;                           // plausible strides of the side before the median test
  double median_tolerance = 0.3;                  // relative
};

// One frame's input beyond the events.
struct CycleFrame {
  double time = 0;
  const Eigen::VectorXd* clinical = nullptr;  // kClinicalCount values (NaN: none)
  // Per side a foot point at rest in early stance (the sole's heel), the same frame as velocity.
  std::array<Eigen::Vector3d, 2> heel{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // the centre of mass's (the travel)
  std::array<double, 2> vertical_load{NAN, NAN};       // N on each foot from the plates
  bool load_shared = false;                             // a loaded plate carries both feet
  double body_weight = NAN;                             // N
};

// Linear interpolation of samples (t[i], y[i]), i < n, t increasing, at kCyclePoints instants
// from t0 to t1; NaN where the samples do not reach. Pure.
void NormalizeCycle(const double* t, const double* y, int n, double t0, double t1, double* out);

class GaitCycles {
 public:
  explicit GaitCycles(const StrideCriteria& criteria = {});
  void Reset();
  // The frame's events (from GaitEventDetector) and its values; returns how many strides are
  // reported at this frame: strides()[0 … count).
  int Step(const CycleFrame& in, const GaitEvent* events, int num_events);
  const std::array<GaitStride, 4>& strides() const { return out_; }
  // The last plausible complete cycle of a side: its clinical variables of that side (kClinicalPerSide
  // rows in ClinicalNames' order) over kCyclePoints columns, and its stride; valid() false before.
  struct Cycle {
    Eigen::MatrixXd curves = Eigen::MatrixXd::Constant(kClinicalPerSide, kCyclePoints, NAN);
    GaitStride stride;
    bool valid = false;
  };
  const Cycle& last_cycle(int side) const { return cycle_[side]; }

 private:
  struct Side {
    bool in_stride = false, in_stance = false;
    double strike = NAN, foot_off = NAN, last_strike = NAN;
    bool strike_on_plate = false, off_on_plate = false;
    bool load_shared = false;  // in this stance
    Eigen::Vector3d heel_at_strike = Eigen::Vector3d::Zero();
    int n = 0;      // samples of this stride
    int n_stance = 0;  // of which in the stance
    std::array<double, kMaxStrideFrames> t{}, load{};
    std::array<Eigen::Vector2d, kMaxStrideFrames> velocity{};  // the pelvis's, horizontal
    // Per sample (row) the side's clinical variables (columns: each variable's samples contiguous).
    Eigen::MatrixXd values = Eigen::MatrixXd::Zero(kMaxStrideFrames, kClinicalPerSide);
    double ds_time = 0;  // both feet down within the stride, s
    GaitStride stride;
    std::array<double, 5> recent{};  // the last plausible strides' durations (a ring)
    int num_recent = 0;
  };
  // The stride's verdict (nullptr: plausible); a plausible complete one joins sd.recent.
  const char* Judge(Side& sd, const GaitStride& g) const;
  void StanceDone(int s, const CycleFrame& in, double foot_off, bool on_plate);
  void StrideDone(int s, const CycleFrame& in, double next_strike, bool on_plate);
  void Emit(const GaitStride& g);

  StrideCriteria criteria_;
  std::array<Side, 2> side_;
  std::array<Cycle, 2> cycle_;
  std::array<GaitStride, 4> out_{};
  int count_ = 0;
  double both_down_since_ = NAN;  // both feet on the ground since (NaN: not both)
};

}  // namespace myolive::biomech
