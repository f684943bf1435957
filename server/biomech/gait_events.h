// Gait events in real time: foot strike and foot off per side, from the force plates where a
// plate measures the foot and from the kinematics for steps off the plates
// (../shared/CLINICAL.md, "Gait events").
//
// Plates: a foot's vertical load (the plates assigned to it, force_plates.h) rising above
// strike_n strikes, falling below off_n lifts it (hysteresis); the event's time is where the
// load crosses strike_n, interpolated between the two frames. Immediate.
//
// Kinematics, from the speed of the foot's slowest point on the ground (the slowest of the
// sole's line from heel to ball and of the heel and toe markers; the tracker's velocities, on a
// treadmill relative to the belt; Ghoussayni 2004, Bruening & Ridge 2014 on the heel and toe):
// - in swing once that speed has stayed above swing_speed for swing_hold_s; its foot off where
//   it last rose through the off level, rest_off × the walking speed and at least off_floor;
// - in stance again once it falls below the strike level, rest_strike × the walking speed and at
//   least strike_floor, at least min_swing_s after the off, and stays below 1.25 × that level
//   for rest_hold_s (a slow swing's foot turns about a point near the sole for a moment); its
//   foot strike where it fell through.
// The walking speed is the pelvis's horizontal speed averaged over travel_tau_s. Why the speed
// rather than Zeni's extremes of the foot ahead of the pelvis (Zeni 2008, the earlier choice
// here): those assume a steady walk; on the virtual lab's passes they missed each pass's first
// foot off and last strike (slower than any walking speed threshold) and erred by 64–75 ms as a
// pass sped up, while the foot's own speed needs no direction of travel and holds from standing,
// in turns, walking backwards and on a treadmill. Why these levels: Bruening & Ridge's toe
// threshold is 0.66 × the walking speed; at 0.5 the Plug-in Gait walk's offs are within 1.7
// frames and the virtual lab's within 25 ms (at 0.66: 35–55 ms late); the floors are above the
// tracker's velocity error as a foot starts to turn from standing (0.2–0.3 m/s with the 2025
// paper's noise). A kinematic event waits `confirm_s` after its time: a plate event of the same kind and
// side within that window supersedes it, and none is emitted while a plate carries the foot.
//
// Events alternate per side (strike, off, strike, …); one out of turn is dropped. Does not
// allocate.
#pragma once

#include <Eigen/Core>
#include <algorithm>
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
  double confirm_s = 0.08;     // s a kinematic event waits for a plate event to supersede it
  double travel_tau_s = 0.3;   // s, the walking speed's averaging time
  double swing_speed = 0.4;    // m/s, the foot's slowest point above it for swing_hold_s: swing
  double swing_hold_s = 0.05;  // s
  double rest_off = 0.5;       // off level / walking speed,
  double off_floor = 0.3;      // m/s, at least
  double rest_strike = 0.3;    // strike level / walking speed,
  double strike_floor = 0.2;   // m/s, at least
  double min_swing_s = 0.2;    // s from the off before a strike
  double rest_hold_s = 0.03;   // s a strike's foot stays below 1.25 × the strike level
};

// One frame's input, in the lab's (on a treadmill, the belt's) frame.
struct GaitFrame {
  double time = 0;
  // Vertical load on each foot from the plates assigned to it (N); NaN: no plate measures it.
  std::array<double, 2> plate_load{NAN, NAN};
  // Per side the speed of the foot's slowest point on the ground (m/s); NaN: unknown (no
  // kinematic events for that foot).
  std::array<double, 2> foot_speed{NAN, NAN};
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // the pelvis's
};

class GaitEventDetector {
 public:
  explicit GaitEventDetector(const GaitEventOptions& options = {});
  void Reset();
  // The events found at this frame, in time order: events()[0 … count).
  int Step(const GaitFrame& in);
  // At the end of a take: the kinematic events still waiting (for their confirmation window, or
  // a swing begun but not yet held for swing_hold_s), as Step's.
  int Flush();
  const std::array<GaitEvent, 8>& events() const { return out_; }
  const GaitEventOptions& options() const { return opt_; }

 private:
  struct Side {
    bool loaded = false;      // a plate carries the foot
    double last_load = NAN;   // the previous frame's plate load
    double prev_t = 0;        // the previous frame's time
    bool in_stance = false;   // the last event was a strike
    bool any_event = false;
    double last_plate_time[2] = {-1e300, -1e300};  // per kind
    int moving = -1;          // by the foot's speed: 1 swing, 0 stance, −1 not yet known
    double fast_since = NAN;  // since when the foot has moved faster than swing_speed
    double slow_since = NAN;  // in swing: when it fell below the strike level (a strike to be)
    double off_time = NAN;    // the last foot off's, by the foot's speed
    bool pending = false;     // a kinematic event waiting for confirmation
    GaitEvent candidate;
    // The last frames' time, foot speed and walking speed (a ring).
    static constexpr int kHistory = 128;
    std::array<double, kHistory> hist_t{}, hist_v{}, hist_walk{};
    int hist_n = 0, hist_end = 0;
  };
  void Emit(const GaitEvent& e);
  void PlateEvents(int s, const GaitFrame& in);
  void SpeedEvents(int s, double now);
  // The levels the foot's speed is held to at a walking speed.
  double StrikeLevel(double walk) const { return std::max(opt_.strike_floor, opt_.rest_strike * walk); }
  double OffLevel(double walk) const { return std::max(opt_.off_floor, opt_.rest_off * walk); }
  void SwingBegins(int s);
  void Candidate(int s, GaitEventKind kind, double t);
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
