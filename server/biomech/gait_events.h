// Gait events in real time: foot strike and foot off per side, from the force plates where a
// plate measures the foot and from the kinematics for steps off the plates
// (../shared/CLINICAL.md, "Gait events").
//
// Plates: a foot's vertical load (the plates assigned to it, force_plates.h) rising above
// strike_n strikes, falling below off_n lifts it (hysteresis); the event's time is where the
// load crosses strike_n, interpolated between the two frames. Immediate.
//
// Kinematics, in two stages. Which step (Zeni, Richards & Higginson 2008, generalized to the
// direction of travel): the foot's horizontal distance ahead of the pelvis along the direction
// of travel, d(t), peaks near foot strike and is least near foot off — robust (one extreme per
// step, no floor height, no speed threshold; holds overground, walking backwards — the
// direction of travel, not the pelvis's facing — and on a treadmill in the belt's frame). The
// extremes are found by a peak detector with hysteresis (a maximum is one once d has fallen
// `hysteresis_m` below it; then the minimum alike), their times refined by a parabola through
// the three samples about them; a foot off is at its time (at the end of a take, Flush, a
// minimum the toe has risen from by a quarter of the hysteresis counts). When, for a strike
// walking forwards (a speed threshold as Bruening & Ridge 2014's, on the foot as a whole): the
// heel lands after Zeni's maximum, where the foot moves as fast as the pelvis — by 40–50 ms on a
// Plug-in Gait walk, more where the swing slows before it lands — so the strike is where the
// foot's slowest point on the ground (FootContactPoints' heel and ball, the heel and toe
// markers) falls below `rest_strike` × the walking speed (the pelvis's horizontal speed),
// searched from Zeni's time forwards (or backwards if the foot has stopped already), at most
// `max_shift_s` from it (else Zeni's time stands). Walking backwards the toes land first and
// Zeni's time stands. The speeds are the tracker's (its velocity state).
// A kinematic event waits `confirm_s` after its time: a plate event of the same kind and side
// within that window supersedes it, and none is emitted while a plate carries the foot.
// Kinematic events need a walking speed ≥ min_speed; the direction of travel and that speed are
// the pelvis's velocity averaged over travel_tau_s (a slow walk's velocity turns with its noise).
//
// Events alternate per side (strike, off, strike, …); one out of turn is dropped. Does not
// allocate.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

namespace myolive::biomech {

enum class GaitEventKind { kFootStrike, kFootOff };
enum class GaitEventSource { kPlate, kKinematic };

struct GaitEvent {
  int side = 0;  // 0 right, 1 left (the model's feet order)
  GaitEventKind kind = GaitEventKind::kFootStrike;
  GaitEventSource source = GaitEventSource::kPlate;
  double time = 0;  // s, the input's clock (may precede the frame that reports it)
};

struct GaitEventOptions {
  double strike_n = 20;        // N (CLINICAL.md: 20 N is common; BTK 10, pyCGM2 25)
  double off_n = 10;           // N
  double hysteresis_m = 0.02;  // m, of d(t) around its extremes
  double confirm_s = 0.08;     // s a kinematic event waits for a plate event to supersede it
  double min_speed = 0.2;      // m/s, walking speed for kinematic events
  double travel_tau_s = 0.3;   // s, the direction of travel's averaging time
  double rest_strike = 0.3;    // strike: the foot's slowest point below this × walking speed
  double max_shift_s = 0.15;   // s, the speed crossing's farthest from Zeni's maximum
};

// One frame's input: positions in the lab (or, on a treadmill, the belt's) frame.
struct GaitFrame {
  double time = 0;
  // Vertical load on each foot from the plates assigned to it (N); NaN: no plate measures it.
  std::array<double, 2> plate_load{NAN, NAN};
  // Per side the foot's points whose extremes mark the events: Zeni's heel marker (strike) and
  // toe marker (off), or the ankle for both where the protocol lacks them.
  std::array<Eigen::Vector3d, 2> heel{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<Eigen::Vector3d, 2> toe{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  // Per side the speed of the foot's slowest point on the ground (its heel and ball on the sole,
  // the heel and toe markers), m/s; NaN: unknown (then Zeni's times stand).
  std::array<double, 2> foot_speed{NAN, NAN};
  Eigen::Vector3d pelvis = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // the pelvis's (travel), same frame
  Eigen::Vector3d facing = Eigen::Vector3d::UnitX();   // the pelvis's forward axis
};

class GaitEventDetector {
 public:
  explicit GaitEventDetector(const GaitEventOptions& options = {});
  void Reset();
  // The events found at this frame, in time order: events()[0 … count).
  int Step(const GaitFrame& in);
  // At the end of a take: the kinematic events still waiting (for their confirmation window or
  // the search for their time), as Step's.
  int Flush();
  const std::array<GaitEvent, 8>& events() const { return out_; }
  const GaitEventOptions& options() const { return opt_; }

 private:
  struct Side {
    bool loaded = false;      // a plate carries the foot
    double last_load = NAN;   // the previous frame's plate load
    bool in_stance = false;   // the last event was a strike
    bool any_event = false;
    double last_plate_time[2] = {-1e300, -1e300};  // per kind
    // Peak detector on d(t): looking for a maximum (strike) or a minimum (off).
    bool seek_max = true;
    double ext_d = NAN, ext_t = 0, before_d = NAN, after_d = NAN, dt = 0;
    double prev_d[2] = {NAN, NAN}, prev_t = 0;  // d of the heel and of the toe
    bool refining = false;  // Zeni's extreme found, its time sought
    GaitEventKind zeni_kind = GaitEventKind::kFootStrike;
    double zeni_t = 0;
    bool pending = false;  // a kinematic event waiting for confirmation
    GaitEvent candidate;
    // The last frames' foot speed over the walking speed (a ring).
    static constexpr int kHistory = 128;
    std::array<double, kHistory> hist_t{}, hist_r{};
    int hist_n = 0, hist_end = 0;
  };
  void Emit(const GaitEvent& e);
  void PlateEvents(int s, const GaitFrame& in);
  void KinematicCandidate(int s, const GaitFrame& in);
  void Extreme(int s, double now, const double* d_now, const double* prev, double prev_t);
  bool StrikeTime(const Side& sd, double* t) const;
  void Refine(int s, double now);
  void Confirm(int s, double now);

  GaitEventOptions opt_;
  Eigen::Vector2d travel_ = Eigen::Vector2d::Constant(NAN);  // the pelvis's velocity, averaged
  double last_time_ = NAN;
  std::array<Side, 2> side_;
  std::array<GaitEvent, 8> out_{};
  int count_ = 0;
};

const char* ToString(GaitEventKind k);    // "Foot Strike", "Foot Off" (Vicon's labels)
const char* ToString(GaitEventSource s);  // "plate", "kinematic"

}  // namespace myolive::biomech
