// Muscle paths and the exact moment-arm matrix (2023 paper, section 2.4).
//
// A muscle is a chain of path points on bodies (fixed, conditional or moving, see MusclePoint);
// its length is the sum of the straight segments between the active points. J (n_F × n_z) maps
// the Cartesian velocities ẏ of Eq. (20) (ẏ = B ż, power-conjugate to the efforts T) to the
// muscles' shortening rates, −L̇ = J ẏ, so that the muscle forces F produce the efforts
// T_F = Jᵀ F. Per segment a→b with unit vector u (a to b), a spherical joint with centre c whose
// subtree holds b but not a adds R_WPᵀ (u × (b − c)) to its columns (the moment of the pull −u
// on b about c, in the parent's axes), a joint whose subtree holds a adds R_WPᵀ ((a − c) × u);
// a revolute joint the same moments along its axis; a moving point adds −(u · ∂p/∂θ) ∂θ/∂ẏ,
// signed like its end of the segment. Muscles must not cross free or universal joints (the root's
// columns of J are zero: muscle forces are internal).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

struct MuscleWorkspace {
  explicit MuscleWorkspace(const Model& model);

  Eigen::Matrix3Xd p_W;          // world position of every path point (active or not)
  Eigen::Matrix3Xd dp_W;         // moving points: ∂p_W/∂θ (zero for others)
  std::vector<uint8_t> active;   // per path point
  Eigen::VectorXd length;        // n_F, m
  Eigen::MatrixXd J;             // n_F × n_z (CalcMomentArms)
  // Per body: θ of its proximal joint (spherical joints; 0 elsewhere) and ∂θ/∂ẏ_joint.
  std::vector<double> theta;
  std::vector<Eigen::Vector3d> dtheta;
  std::vector<int> depth;  // per body: joints between it and the root
};

// θ of the spherical joint of `body`: the rotation of the body relative to its parent about the
// parent's −y axis, −atan2(R(0,2), R(2,2)) of R = R_WPᵀ R_WB; *grad receives ∂θ/∂ω_rel with
// ω_rel the relative angular velocity in the parent's axes (= ẏ of the joint).
double MuscleFlexionAngle(const Model& model, const KinematicsWorkspace& kin, int body,
                          Eigen::Vector3d* grad = nullptr);

// Path-point positions, which points are active and the muscle lengths, from the poses in kin
// (CalcBodyPoses). Does not allocate.
void CalcMusclePaths(const Model& model, const KinematicsWorkspace& kin, MuscleWorkspace* ws);

// J from the paths in ws (CalcMusclePaths first). Does not allocate.
void CalcMomentArms(const Model& model, const KinematicsWorkspace& kin, MuscleWorkspace* ws);

// Calls f(point, force) for both ends of every active segment with the force the muscle, of
// tension force[m] (N), exerts on that end (world axes): each end is pulled towards the other.
template <class F>
void ForEachMuscleForce(const Model& model, const MuscleWorkspace& ws,
                        const Eigen::Ref<const Eigen::VectorXd>& force, F&& f) {
  for (int m = 0; m < model.num_muscles(); ++m) {
    const Muscle& mu = model.muscles[m];
    int prev = -1;
    for (int k = mu.first_point; k < mu.first_point + mu.num_points; ++k) {
      if (!ws.active[k]) continue;
      if (prev >= 0) {
        const Eigen::Vector3d pull = force[m] * (ws.p_W.col(k) - ws.p_W.col(prev)).normalized();
        f(prev, pull);
        f(k, Eigen::Vector3d(-pull));
      }
      prev = k;
    }
  }
}

}  // namespace myolive::biomech
