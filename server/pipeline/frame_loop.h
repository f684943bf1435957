// The per-frame chain, written once, in data-flow order: the tracker (labeling, EKF-K, inverse
// dynamics, EKF-D: tracker.h), the muscles (static optimization and joint reactions), the
// clinical library (Plug-in Gait angles, moments, powers) with its plausibility checks, the gait
// events, and the frame's encoding (myolive.v1.Frame). The live runtime, reprocessing and `process` drive
// it alike, so the same raw frames give the same frames on each path
// (tests/api/frame_paths_test.cc compares them bit for bit).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <vector>

#include "myolive/v1/live.pb.h"
#include "server/biomech/clinical.h"
#include "server/biomech/gait_cycles.h"
#include "server/biomech/gait_events.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/muscle_analysis.h"
#include "server/biomech/muscles.h"
#include "server/pipeline/frame_source.h"
#include "server/pipeline/tracker.h"

namespace myolive::pipeline {

// Poses, estimated markers and muscle paths of a frame from its coordinates z (kin and mus
// sized for m). The live frames and the recorded ones read back for review are filled alike.
void FillGeometry(const biomech::Model& m, const Eigen::Ref<const Eigen::VectorXd>& z,
                  biomech::KinematicsWorkspace* kin, biomech::MuscleWorkspace* mus, v1::Frame* f);

// What is recorded of an input frame (points and plates as float, NaN: unseen), and back. The
// frame's arrival is not recorded.
void EncodeRawFrame(uint64_t number, const SourceFrame& in, v1::RawFrame* raw);
void DecodeRawFrame(const v1::RawFrame& raw, SourceFrame* in);

// A frame's results beyond the tracker's: the muscle stage, the anatomical plausibility and the
// gait events.
struct FrameResult : TrackResult {
  // The reported frame (reported: the tracker's lag may hold frames back): its number, time and
  // arrival.
  uint64_t number = 0;
  double time = 0;
  std::chrono::steady_clock::time_point arrival{};
  // The muscle stage (tracked frames of models with muscles).
  biomech::StaticOptimizationStatus muscle_status = biomech::StaticOptimizationStatus::kConverged;
  int muscle_iterations = 0;
  // Anatomical plausibility (tracked frames with clinical variables): the first variable beyond
  // its physiological range with its side, e.g. "right knee rotation" (a static string; nullptr:
  // none), its value (deg), and the axial rotations of the thighs and shanks to the pelvis
  // (AxialRotationsToPelvis).
  const char* implausible = nullptr;
  double implausible_value = 0;
  std::array<double, 4> axial{};
  // Gait events found at this frame (tracked frames): events[0 … num_events).
  std::array<biomech::GaitEvent, 8> events{};
  int num_events = 0;
  // Strides reported at this frame (a complete one's cycle: FrameLoop::cycles().last_cycle).
  std::array<biomech::GaitStride, 4> strides{};
  int num_strides = 0;
};

class FrameLoop {
 public:
  // `calibrated` (kept by the caller): skip scaling, label the pose only.
  FrameLoop(const biomech::Model& reference, const TrackerOptions& options,
            const biomech::Model* calibrated = nullptr);
  // A new tracker with these options (a subject chosen, a reinitialization).
  void Reset(const TrackerOptions& options, const biomech::Model* calibrated);

  // One input frame through the chain into *out (cleared first). `labeled` as in Tracker::Step.
  // Allocates nothing once *out has been through a few frames (its fields keep their capacity).
  // With the tracker's lag (the EKF-D's smoother) *out is the frame that many frames back
  // (result.number), none (reported = false) for the first of them.
  const FrameResult& Step(uint64_t number, const SourceFrame& in, bool labeled, v1::Frame* out);
  // At the end of a take: the next frame the lag still holds into *out (reported = false: none
  // left). Call until then, before FlushGaitEvents.
  const FrameResult& Flush(v1::Frame* out);

  // At the end of a take: the gait events still waiting for confirmation, appended to *out.
  void FlushGaitEvents(std::vector<biomech::GaitEvent>* out);

  const Tracker& tracker() const { return *tracker_; }
  const biomech::MuscleAnalysis& muscles() const { return muscles_; }
  const biomech::GaitCycles& cycles() const { return cycles_; }
  // Clinical variables of the last tracked frame (biomech::ClinicalNames; NaN before one), and
  // the anatomical frames they use (null before the subject is calibrated, or for a model
  // without the clinical segments).
  const Eigen::VectorXd& clinical() const { return clinical_; }
  const biomech::ClinicalModel* clinical_model() const { return clinical_model_ ? &*clinical_model_ : nullptr; }
  // After a tracked Step: per body, the sum of squared residuals (m²) of its labeled points
  // against the estimated markers, and their count.
  const std::vector<double>& body_residual_ss() const { return body_ss_; }
  const std::vector<int>& body_residual_count() const { return body_n_; }

 private:
  void Muscles();
  void Clinical();
  // The chain after the tracker, for the frame it reported (this input's, or one held back).
  const FrameResult& Finish(uint64_t number, double time, std::chrono::steady_clock::time_point arrival,
                            const Eigen::Ref<const Eigen::Matrix3Xd>& points, const Eigen::Vector3d& ground_velocity,
                            const Eigen::Vector3d& ground_travel, v1::Frame* out);
  // The frames' inputs the tracker's lag holds back.
  struct HeldInput {
    uint64_t number = 0;
    double time = 0;
    std::chrono::steady_clock::time_point arrival{};
    Eigen::Matrix3Xd points;  // its first `columns`
    int columns = 0;
    Eigen::Vector3d ground_velocity = Eigen::Vector3d::Zero(), ground_travel = Eigen::Vector3d::Zero();
  };
  const FrameResult& FinishHeld(v1::Frame* out);  // the next held input's
  void GaitEvents(double time, const Eigen::Vector3d& ground_velocity, const Eigen::Vector3d& ground_travel);
  // A loaded plate with both feet on it: each foot's sole heel or ball over it, within
  // kOnPlateHeight of its surface, the foot slower than kOnPlateSpeed over the ground.
  bool SharedPlate(const std::array<std::array<Eigen::Vector3d, 2>, 2>& sole,
                   const std::array<double, 2>& sole_speed) const;
  static constexpr double kOnPlateHeight = 0.06;  // m
  static constexpr double kOnPlateSpeed = 0.5;    // m/s
  void MakeClinicalModel();
  void Encode(double time, const Eigen::Ref<const Eigen::Matrix3Xd>& points, v1::Frame* f);
  void ResetHeld();
  const biomech::Model& reference_;
  TrackerOptions options_;
  std::unique_ptr<Tracker> tracker_;
  biomech::MuscleAnalysis muscles_;
  std::optional<biomech::ClinicalModel> clinical_model_;
  Eigen::VectorXd clinical_ = Eigen::VectorXd::Constant(biomech::kClinicalCount, NAN);
  biomech::GaitEventDetector gait_;
  biomech::GaitCycles cycles_;
  // Per side the heel and toe markers the feet's speed also takes (-1: none).
  std::array<int, 2> heel_marker_{-1, -1}, toe_marker_{-1, -1};
  FrameResult result_;
  // The ground under the feet: its velocity at the last frame and its travel since the start.
  Eigen::Vector3d ground_velocity_ = Eigen::Vector3d::Zero(), ground_travel_ = Eigen::Vector3d::Zero();
  double last_time_ = NAN;
  std::vector<HeldInput> held_;  // tracker lag + 1, by the tracker's step
  biomech::KinematicsWorkspace kin_;
  biomech::MuscleWorkspace mus_;
  std::vector<double> body_ss_;
  std::vector<int> body_n_;
};

}  // namespace myolive::pipeline
