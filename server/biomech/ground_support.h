// The feet on the ground beside the plates, for the full-body EKF-D (the 2025 paper's remedy
// is more plates). A loaded foot that no plate measures keeps its reaction as a free state of the
// filter (unmeasured: no weight on it); what the filter is told instead:
//  - whether the foot is on the ground, from a kinematic estimate independent of the filter (the
//    EKF-K's): each contact point (heel, ball: FootContactPoints) is on the ground while within
//    kHeight of the lowest it has been, slower than kOnSpeed (then kOffSpeed) and not rising
//    faster than kRise; a foot with no point on the ground is in the air (its reaction a measured
//    zero) once its ankle is kAirborne above its lowest or its slowest point moves faster than
//    kLanding; between (landing, lifting) its reaction is free;
//  - the free feet's wrenches together are the inverse dynamics' root residual of the independent
//    estimate (the wrench no plate measured; σ kSigmaResidualForce, kSigmaResidualMoment): the
//    filter's own free reaction otherwise ran 150 N low through single support (its velocities
//    absorbed the markers' innovations; docs/ekf-d.md);
//  - with both feet free (the loads' split is statically indeterminate: no motion tells it) the
//    split is a model's: each foot's centre of pressure at its contact points' centre (or its
//    lower point while landing or lifting; the moment about it zero but for kSigmaCop × its
//    load), no free moment (kSigmaFreeMoment), and the two forces parallel (each foot's shear its
//    share of the vertical: the distribution of the smooth-transition models, Ren et al. 2008,
//    Karatsidis et al. 2017) — linear rows in the reactions (EffortRows) at the predicted pose;
//  - optionally (a plant with contact rows, FullBodyPriors::sigma_contact) each point on the
//    ground as a pseudo-marker where the filter's last estimate had it: a zero-velocity
//    measurement at the frame's step. Measured on the virtual gait it made the efforts worse
//    (docs/ekf-d.md).
// One per filter; allocates nothing after construction; the caller computes the poses.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "server/biomech/ekf_d.h"
#include "server/biomech/full_body_plant.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

class GroundSupport {
 public:
  enum class Foot { kAir, kFree, kMeasured };
  static constexpr double kHeight = 0.08;     // m above the point's lowest
  static constexpr double kRise = 0.25;       // m/s upwards
  static constexpr double kOnSpeed = 0.3;     // m/s
  static constexpr double kOffSpeed = 0.6;    // m/s
  static constexpr double kLanding = 1.0;     // m/s: a foot slower than this near the floor is not in the air
  static constexpr double kAirborne = 0.05;   // m above the ankle's lowest
  static constexpr double kSigmaCop = 0.02;   // m
  static constexpr double kSigmaFreeMoment = 5;  // N·m
  static constexpr double kSigmaShear = 20;   // N
  static constexpr double kSigmaResidualForce = 100;  // N
  static constexpr double kSigmaResidualMoment = 30;  // N·m
  static constexpr int kMaxRows = 14;         // EffortRows: the split's 8, the residual's 6

  // Both held by reference; the model needs two feet.
  GroundSupport(const Model& model, const FullBodyPlant& plant);
  void Reset();  // forgets the contacts (the floor's height is kept)

  // Before the prediction: the points on the ground from the independent estimate — its poses
  // and velocities in `kin` (a frame without one: Reset).
  void Observe(const KinematicsWorkspace& kin);
  // The plant's contact rows of y (the filter's measurements), if it has them: the points on the
  // ground where the filter's last estimate has them (its poses in `kin`), NaN for the others.
  void ContactRows(const KinematicsWorkspace& kin, Eigen::Ref<Eigen::VectorXd> y) const;
  // A foot no plate measures: in the air or free (after Observe).
  Foot Unmeasured(int foot) const { return air_[foot] ? Foot::kAir : Foot::kFree; }
  bool on_ground(int foot) const { return contact_[2 * foot] || contact_[2 * foot + 1]; }
  bool in_contact(int foot, int point) const { return contact_[2 * foot + point]; }
  // After the prediction (`kin`: its poses; T: its efforts): the split's rows when both feet are
  // free and on the ground; none otherwise.
  void SplitRows(const KinematicsWorkspace& kin, const Eigen::Ref<const Eigen::VectorXd>& T, const Foot* feet,
                 EffortRows* rows) const;
  // Appends: the free feet's wrenches together are the inverse dynamics' root residual (the
  // independent estimate's: force, and moment about its pelvis origin P, world axes), at the
  // predicted poses `kin`; none without a free foot or with a residual not finite.
  void ResidualRows(const KinematicsWorkspace& kin, const Eigen::Vector3d& P,
                    const Eigen::Ref<const Eigen::VectorXd>& residual, const Foot* feet, EffortRows* rows) const;
  // Both: the frame's rows.
  void Rows(const KinematicsWorkspace& kin, const Eigen::Ref<const Eigen::VectorXd>& T, const Eigen::Vector3d& P,
            const Eigen::Ref<const Eigen::VectorXd>& residual, const Foot* feet, EffortRows* rows) const;

 private:
  const Model& model_;
  const FullBodyPlant& plant_;
  int nf_;
  std::vector<double> lowest_;  // per point, then per foot's ankle
  std::vector<char> contact_, air_;  // bools
};

}  // namespace myolive::biomech
