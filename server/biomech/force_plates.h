// Force plates: centre of pressure and the assignment of plates to feet (2023 paper, §2.3.2).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

constexpr int kMaxPlates = 16;

// One plate's measured ground reaction: the force on the subject and its moment about the
// plate's origin (ForcePlate::origin), both in lab axes. Drivers convert to this.
struct PlateSample {
  Eigen::Vector3d f_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_WO = Eigen::Vector3d::Zero();
};

// Plate axes and surface from its corners (C3D order): x̂ ∥ (C1−C2)+(C4−C3),
// ŷ ∥ (C1−C4)+(C2−C3) made orthogonal, ẑ = x̂ × ŷ; surface centre = mean of the corners.
struct PlateFrame {
  Eigen::Matrix3d R_WP;
  Eigen::Vector3d center_W;
};
PlateFrame CalcPlateFrame(const ForcePlate& plate);

// Is the point (lab) over the plate's surface rectangle (its projection along the plate's ẑ)?
bool OverPlate(const ForcePlate& plate, const Eigen::Vector3d& point);

// The plate with its corners in reverse order when its ẑ points down (AMTI's own axes), so that
// the model's plate faces up (normal force positive under load); the surface is unchanged.
ForcePlate FacingUp(ForcePlate plate);

struct PlateReading {
  double normal_force = 0;  // F · ẑ (the vertical load when the plate faces up)
  bool loaded = false;      // normal_force above the threshold
  Eigen::Vector3d cop_W = Eigen::Vector3d::Zero();  // centre of pressure on the surface
  double free_moment = 0;   // about ẑ at the centre of pressure
};

// Centre of pressure of a wrench (force F and moment M about O, world axes) on the plane through
// O + h·ẑ with normal ẑ = R.col(2): the point p of that plane with M = (p − O) × F + τ ẑ, and the
// free moment τ. Requires F · ẑ ≠ 0.
struct CenterOfPressure {
  Eigen::Vector3d point;
  double free_moment;
};
CenterOfPressure CalcCenterOfPressure(const Eigen::Vector3d& F_W, const Eigen::Vector3d& M_WO,
                                      const Eigen::Vector3d& O_W, const Eigen::Matrix3d& R_WP,
                                      double h);

// Centre of pressure on the plate's surface, recomputed only above `threshold` newtons of
// normal force (default 1.0 N, the paper's); otherwise the surface centre and zero.
PlateReading CalcPlateReading(const ForcePlate& plate, const PlateSample& sample,
                              double threshold = 1.0);

struct PlateAssignment {
  int num_plates = 0;
  std::array<int, kMaxPlates> foot{};  // index into model.feet for each plate, -1: none
  std::array<PlateReading, kMaxPlates> reading{};
};

// The paper's six steps, for any number of plates: the most loaded plate goes to the foot whose
// centre of gravity is nearest its centre of pressure, the second most loaded to the other foot,
// any further plate to the foot nearest its centre of pressure; a per-foot load (ForcePlate::foot)
// goes to its foot and takes no part in those steps. Then each plate's wrench is
// moved to its foot's centre of gravity and added to external[foot]. Requires kin to hold the
// poses; samples.size() == model.force_plates.size() ≤ kMaxPlates. external is cleared for the
// feet first. Does not allocate.
void AssignPlatesToFeet(const Model& model, const KinematicsWorkspace& kin,
                        const PlateSample* samples, int num_samples, double threshold,
                        PlateAssignment* assignment, std::vector<BodyWrench>* external);

// One frame of inverse dynamics with measured plates: poses and velocities at (z, ż) into kin,
// the ground reactions cleared, the plates assigned to the feet (samples: one per model plate;
// num_samples 0: no plate data), then T into dyn->T. Does not allocate.
void SolveInverseDynamicsWithPlates(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& z,
                                    const Eigen::Ref<const Eigen::VectorXd>& zdot,
                                    const Eigen::Ref<const Eigen::VectorXd>& zddot,
                                    const PlateSample* samples, int num_samples,
                                    KinematicsWorkspace* kin, DynamicsWorkspace* dyn,
                                    PlateAssignment* assignment, double threshold = 1.0);

// World position of a body's centre of gravity.
inline Eigen::Vector3d CenterOfGravity(const Model& model, const KinematicsWorkspace& kin, int b) {
  return kin.p_WB[b] + kin.R_WB[b] * model.bodies[b].p_BG;
}

// The whole body's centre of mass (kin holds the poses) and its velocity (and the velocities).
inline Eigen::Vector3d CenterOfMass(const Model& model, const KinematicsWorkspace& kin) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double mass = 0;
  for (int b = 0; b < model.num_bodies(); ++b)
    sum += model.bodies[b].mass * CenterOfGravity(model, kin, b), mass += model.bodies[b].mass;
  return sum / mass;
}
inline Eigen::Vector3d CenterOfMassVelocity(const Model& model, const KinematicsWorkspace& kin) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double mass = 0;
  for (int b = 0; b < model.num_bodies(); ++b) {
    const Body& B = model.bodies[b];
    sum += B.mass * (kin.v_WBo[b] + kin.w_WB[b].cross(kin.R_WB[b] * B.p_BG)), mass += B.mass;
  }
  return sum / mass;
}

}  // namespace myolive::biomech
