// The EKF-D as a stage of the causal pipeline (2025 paper), after the EKF-K: the EKF-K labels the
// markers and reboots; the EKF-D (the full body with its efforts and the feet's reactions as
// states, FullBodyEkfDOptions and FullBodyPriors::Recommended) gives the frame's kinematics and
// efforts. It starts from the EKF-K's state and the inverse dynamics' efforts `delay` seconds
// into each stretch of consecutive tracked frames (before that the EKF-K's results stand), and
// whenever it stopped within a stretch it starts again at the next frame it can run. Its step is
// fixed at 1/rate: a gap in the frames begins a stretch. Each frame the plates are assigned to
// the feet at the predicted pose by the paper's rule; a foot on no loaded plate is
// biomech::GroundSupport's, from the EKF-K's kinematics: in the air (a measured zero) or on the
// ground beside the plates, its reaction then estimated (a free state; with both feet so, their
// split modelled by GroundSupport's rows) — `estimated(foot)` says which. The EKF-D stops after
// a failed correction, and when its markers lie 5 cm from the EKF-K's on average (a track lost
// without a failed correction); the EKF-K's estimate then stands.
// With `lag` > 0, a fixed-lag smoother (biomech/fixed_lag_smoother.h) follows each run: once a
// run is `lag` frames old, each Step also gives frame k − lag's state smoothed with the frames
// since — its efforts without the filter's delay (≈ 13 ms).
// One instance per pipeline thread; Step allocates nothing.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "server/biomech/ekf_d.h"
#include "server/biomech/fixed_lag_smoother.h"
#include "server/biomech/force_plates.h"
#include "server/biomech/full_body_plant.h"
#include "server/biomech/ground_support.h"
#include "server/biomech/inverse_dynamics.h"

namespace myolive::pipeline {

class EkfDStage {
 public:
  // `model` is held by reference (the tracker's, scaled in place; its structure must not change).
  // Throws std::invalid_argument without a positive rate or feet. `threads`: EkfDOptions.threads.
  EkfDStage(const biomech::Model& model, double rate, double delay = 0.2, int threads = 1, int lag = 0);

  // The next tracked frame begins a stretch (a reboot, an untracked frame).
  void Reset() { running_ = false, have_time_ = false; }
  // One tracked frame: the EKF-K's state (z, ż), the inverse dynamics' efforts T (n_z, root
  // first) and the feet's wrenches about their centres of gravity (`external`, per body) at it,
  // the labeled markers y (3 per protocol marker, NaN: unseen) and the plate samples (one per
  // model plate, or none). True when the EKF-D's estimate is this frame's.
  bool Step(double t, const Eigen::Ref<const Eigen::VectorXd>& z, const Eigen::Ref<const Eigen::VectorXd>& zd,
            const Eigen::VectorXd& T, const std::vector<biomech::BodyWrench>& external,
            const Eigen::Ref<const Eigen::VectorXd>& y, const std::vector<biomech::PlateSample>& plates);

  // After a true Step: the estimate, z̈ from its dynamics, and the feet's wrenches about their
  // centres of gravity (per body, zero elsewhere) as the inverse dynamics take them.
  auto z() const { return ekf_.z(); }
  auto zd() const { return ekf_.zd(); }
  const Eigen::VectorXd& zdd() const { return zdd_; }
  const std::vector<biomech::BodyWrench>& external() const { return dynamics_.external(); }
  int starts() const { return starts_; }
  // After a true Step, with `lag` > 0: whether frame k − lag (of this run) is smoothed, and then
  // its state, z̈ from its dynamics and its feet's wrenches (as external() for frame k).
  bool smoothed() const { return smoothed_; }
  auto smoothed_z() const { return smoother_->smoothed().head(model_.num_dofs); }
  auto smoothed_zd() const { return smoother_->smoothed().segment(model_.num_dofs, model_.num_dofs); }
  const Eigen::VectorXd& smoothed_zdd() const { return zdd_s_; }
  const std::vector<biomech::BodyWrench>& smoothed_external() const { return external_s_; }
  int lag() const { return smoother_ ? smoother_->lag() : 0; }
  // After a true Step: the foot's reaction is the filter's estimate (on the ground, no plate).
  bool estimated(int foot) const { return feet_[foot] == biomech::GroundSupport::Foot::kFree; }
  static constexpr double kMaxDeparture = 0.05;  // m, mean distance of its markers from the EKF-K's

 private:
  bool NearTheEkfK();  // after a correction, against m_k_ (the EKF-K's markers)

  const biomech::Model& model_;
  biomech::FullBodyPlant plant_;
  biomech::EkfD ekf_;
  biomech::FullBodyPlant dynamics_;  // z̈ and the feet's wrenches at the estimate (plant_ is the
                                     // filter's, busy on its helper after a correction)
  double dt_, delay_;
  biomech::KinematicsWorkspace kin_;
  biomech::PlateAssignment assignment_;
  std::vector<biomech::BodyWrench> plates_on_;
  biomech::GroundSupport ground_;
  biomech::EffortRows rows_;
  std::vector<biomech::GroundSupport::Foot> feet_;
  Eigen::VectorXd y_, r_, T_, zdd_, p0_, m_k_;
  biomech::DynamicsWorkspace id_;  // a start's efforts with the free feet's share of the residual
  Eigen::VectorXd rest_;           // zeros
  std::unique_ptr<biomech::FixedLagSmoother> smoother_;  // with lag > 0
  bool smoothed_ = false;
  Eigen::VectorXd zdd_s_;
  std::vector<biomech::BodyWrench> external_s_;
  bool running_ = false, have_time_ = false;
  double stretch_ = 0, t_prev_ = 0;
  int starts_ = 0;
};

}  // namespace myolive::pipeline
