// The tracking state machine of the real-time pipeline (2023 paper §3.1): waiting for markers →
// pose-based labeling and scaling → tracking with the EKF-K and on-the-fly labeling → reboot
// (labeling again, scale factors kept) when too many markers are lost or the innovation grows
// too large; then, on each tracked frame, the inverse dynamics with the plates' loads and, with
// TrackerFilter::kEkfD, the EKF-D. The muscles and the clinical variables follow in the frame
// loop (frame_loop.h). One instance per pipeline thread; Step() allocates nothing while tracking.
// With the EKF-D and TrackerOptions::ekf_d_lag > 0 the tracker reports each frame that many
// frames late, with the EKF-D's state smoothed by the frames since (its efforts without the
// filter's delay): Step reports frame k − lag (TrackResult::reported; none for the first lag
// frames), Flush the frames still held at the end.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "server/biomech/clinical.h"
#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/ekf_k.h"
#include "server/biomech/force_plates.h"
#include "server/biomech/joint_centres.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/labeling.h"
#include "server/biomech/muscle_analysis.h"
#include "server/biomech/scaling.h"
#include "server/pipeline/ekf_d_stage.h"

namespace myolive::pipeline {

// The estimate a tracked frame reports: the EKF-K's with the inverse dynamics, or the EKF-D's
// (EkfDStage: the EKF-K still labels and reboots).
enum class TrackerFilter { kEkfK, kEkfD };
// "ekf-k" | "ekf-d"; throws std::invalid_argument naming the choices.
TrackerFilter ParseTrackerFilter(const std::string& s);
const char* ToString(TrackerFilter f);

struct TrackerOptions {
  biomech::EkfKOptions ekf;
  TrackerFilter filter = TrackerFilter::kEkfK;
  double rate = 0;         // Hz, the camera's: the EKF-D's fixed step (required for it)
  double ekf_d_delay = 0.2;  // s of EKF-K tracking before the EKF-D starts
  // The EKF-D on 1 or 2 threads (EkfDOptions.threads): 2 for offline processing; the live
  // pipeline keeps 1 — its thread must not wait on a helper that the scheduler may preempt.
  int ekf_d_threads = 1;
  // Frames the EKF-D's fixed-lag smoother looks ahead (0: its causal estimate, not delayed); the
  // frames are reported this many frames late (20 ms at 100 Hz). With the EKF-K: none.
  int ekf_d_lag = 2;
  biomech::OnlineLabelingOptions online;
  biomech::InitialLabelingOptions initial;
  biomech::AnyPoseLabelingOptions any_pose;  // a calibrated subject away from the reference pose
  biomech::ScalingOptions scaling;
  biomech::StaticOptimizationOptions muscles;
  double subject_mass = 0;          // kg, for the body-segment parameters (0: reference)
  double reboot_lost_fraction = 0.5;  // reboot when more markers than this are lost…
  double reboot_nis = 50;             // …or the normalized innovation exceeds this…
  int reboot_frames = 5;              // …for this many frames in a row
  double max_gap = 0.5;               // s between frames before the filter is restarted
  // A labeled calibration meets Plug-in Gait's anatomical joint centres (biomech/joint_centres.h)
  // computed from its markers and these measurements.
  bool anatomical_joint_centres = false;
  biomech::MomentFrame moment_frame = biomech::MomentFrame::kDistal;  // of the clinical moments
  biomech::SubjectMeasurements measurements;
  double labeled_max_rms = 0.05;      // m: scaling thresholds when the labels are given
  double labeled_max_marker = 0.12;
};

enum class TrackState { kWaiting, kTracking };

// Input columns beyond this are ignored (counted as dropped points).
constexpr int kMaxInputColumns = 4 * biomech::kMaxPoints;

struct StageTimes {
  double label_us = 0, ekf_us = 0, id_us = 0, muscles_us = 0, init_us = 0, ekf_d_us = 0;
};

struct TrackResult {
  TrackState state = TrackState::kWaiting;
  bool tracked = false;     // this frame produced an estimate
  bool initialized = false; // labeling and scaling (or a reboot) succeeded on this frame
  bool any_pose = false;    // …labeled from any pose (LabelFromAnyPose), not near the reference pose
  bool rebooted = false;    // tracking was lost on this frame
  bool dynamic = false;     // the estimate is the EKF-D's
  bool reported = true;     // the step reports a frame (false: the first ekf_d_lag frames; Flush: none left)
  bool smoothed = false;    // the EKF-D's estimate smoothed by the frames after it
  int markers_used = 0, lost = 0, unassigned_points = 0, dropped_points = 0;
  double nis = 0;
  StageTimes times;
};

class Tracker {
 public:
  // `reference`: the unscaled model with its protocol and plates. `calibrated`: a model already
  // scaled and adjusted (stored subject or static trial): scaling is skipped, only the pose is
  // labeled, as in a reboot.
  Tracker(const biomech::Model& reference, const TrackerOptions& options,
          const biomech::Model* calibrated = nullptr);

  // One camera frame: unlabeled points (3 × n; NaN columns are ignored). With `labeled`, the
  // columns are the protocol's markers in order (NaN = missing) and no labeling is needed.
  // plates: one sample per model plate, or empty.
  const TrackResult& Step(double t, const Eigen::Ref<const Eigen::Matrix3Xd>& points, bool labeled,
                          const std::vector<biomech::PlateSample>& plates);
  // At the end of a take: reports the next frame still held (reported = false: none left).
  const TrackResult& Flush();
  // Frames between the step and the frame it reports (0 but with the EKF-D's smoother); with a
  // lag, the steps so far and the one the last report is of (0 …).
  int lag() const { return lag_; }
  long steps() const { return steps_; }
  long reported_step() const { return next_ - 1; }

  bool scaled() const { return scaled_; }
  const biomech::Model& model() const { return model_; }
  const biomech::EkfK& filter() const { return *ekf_; }
  // The reported frame's estimate (the EKF-D's when that frame was dynamic); the getters below
  // are the reported frame's too.
  Eigen::Ref<const Eigen::VectorXd> z() const;
  Eigen::Ref<const Eigen::VectorXd> zd() const;
  Eigen::Ref<const Eigen::VectorXd> zdd() const;
  int ekf_d_starts() const { return ekf_d_ ? ekf_d_->starts() : 0; }
  // The frame's reaction of model.feet[s] is the EKF-D's estimate (on the ground beside the plates),
  // not a plate's or the air's zero.
  bool foot_estimated(int s) const {
    return lag_ ? Held().estimated[s] : dynamic_ && ekf_d_->estimated(s);
  }
  const Eigen::VectorXd& efforts() const { return dyn_.T; }
  const biomech::PlateAssignment& plate_assignment() const { return lag_ ? Held().assignment : assignment_; }
  const std::vector<biomech::BodyWrench>& foot_wrenches() const { return dyn_.external; }
  // The last tracked frame's poses and velocities, and its inverse dynamics (efforts, the
  // feet's wrenches): what the muscle and clinical stages read.
  const biomech::KinematicsWorkspace& kinematics() const { return *kin_; }
  const biomech::DynamicsWorkspace& dynamics() const { return dyn_; }
  // Marker of each input point in the last frame (−1: unlabeled / ghost).
  const std::vector<int>& marker_of_point() const { return lag_ ? Held().marker_of_point : marker_of_point_; }
  const biomech::ScalingResult& last_scaling() const { return scaling_; }
  // The markers the last labeling and scaling fitted (3·n_m, NaN: not fitted; wand markers of
  // a labeled calibration are left out), and why the last failed initialization failed ("" if
  // none failed).
  const Eigen::VectorXd& last_fit() const { return y_fit_; }
  const std::string& last_failure() const { return failure_; }
  int reboots() const { return reboots_; }

 private:
  bool Initialize(const Eigen::Ref<const Eigen::Matrix3Xd>& pts, bool labeled);
  void InverseDynamics(const std::vector<biomech::PlateSample>& plates);
  // With a lag: what a frame reports, held until it is reported.
  struct HeldFrame {
    TrackResult r;
    Eigen::VectorXd z, zd, zdd;
    std::vector<biomech::BodyWrench> external;
    biomech::PlateAssignment assignment;
    std::vector<int> marker_of_point;
    std::array<bool, 2> estimated{};
  };
  HeldFrame& HeldAt(long step) { return held_[static_cast<size_t>(step % static_cast<long>(held_.size()))]; }
  const HeldFrame& Held() const {  // the reported frame's
    return held_[static_cast<size_t>(std::max(next_ - 1, 0L) % static_cast<long>(held_.size()))];
  }
  void Hold();            // this step's frame, and the smoothed one lag frames back
  void Report(long step); // the held frame: result_, kin_ and dyn_ at its estimate

  const biomech::Model& reference_;
  TrackerOptions opt_;
  biomech::Model model_;
  bool scaled_ = false;
  std::unique_ptr<biomech::EkfK> ekf_;
  std::unique_ptr<EkfDStage> ekf_d_;  // with TrackerFilter::kEkfD, once scaled
  bool dynamic_ = false;
  std::unique_ptr<biomech::KinematicsWorkspace> kin_;
  std::unique_ptr<biomech::OnlineLabeler> labeler_;
  biomech::DynamicsWorkspace dyn_;
  biomech::PlateAssignment assignment_;
  biomech::ScalingResult scaling_;
  Eigen::Matrix3Xd points_;
  Eigen::MatrixXd P_post_, dP_;  // position block of the last posterior; what prediction added
  Eigen::VectorXd y_, y_fit_;
  std::vector<int> marker_of_point_, index_of_point_;
  TrackResult result_;
  TrackState state_ = TrackState::kWaiting;
  std::string failure_;
  double t_prev_ = 0;
  int bad_frames_ = 0, reboots_ = 0;
  int lag_ = 0;
  std::vector<HeldFrame> held_;  // lag_ + 1 (with a lag)
  long steps_ = 0, next_ = 0;    // frames stepped; the next to report
};

}  // namespace myolive::pipeline
