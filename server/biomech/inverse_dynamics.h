// Inverse dynamics in the coordinates z, by a recursive Newton–Euler pass (2023 paper, sections 2.3.3–2.3.4, Eqs. 7–21).
//
// The effort vector T (size n_z, laid out body by body like z) is power-conjugate to the
// Cartesian velocities ẏ = B ż of Eq. (20):
//   root (FREE)  [F_x F_y F_z M_x M_y M_z]: the residual wrench on the pelvis, force and moment
//                about the pelvis origin, world axes (ẏ: origin velocity, angular velocity, world)
//   SPHERICAL    the joint's moment on the child, in the parent's axes (ẏ: relative angular
//                velocity in the parent's axes)
//   UNIVERSAL    the moment's components along the two joint axes as they are in the parent
//                frame in the reference pose (for the neck: trunk y, then trunk x); the rest of
//                the moment, along e0 × e1, is a reaction (ẏ: u_i · ω_rel)
//   REVOLUTE     the moment about the axis
// Ground reactions enter as external wrenches on bodies: a force and the moment about the
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

struct BodyWrench {
  Eigen::Vector3d f_W = Eigen::Vector3d::Zero();   // force, world axes
  Eigen::Vector3d n_WG = Eigen::Vector3d::Zero();  // moment about the centre of gravity, world
};

// Per-frame dynamic quantities, sized once from a model.
struct DynamicsWorkspace {
  explicit DynamicsWorkspace(const Model& model);

  std::vector<Eigen::Vector3d> a_WBo;    // origin acceleration
  std::vector<Eigen::Vector3d> alpha_WB; // angular acceleration, world
  std::vector<Eigen::Vector3d> f_WJ;     // force of the joint on the body, world
  std::vector<Eigen::Vector3d> n_WJ;     // moment of the joint on the body about its origin
  std::vector<BodyWrench> external;      // set by the caller (ground reactions); zero default
  Eigen::VectorXd T;                     // n_z: efforts (see the header comment)
};

// Body accelerations from the poses and velocities in `kin` (CalcBodyPoses, CalcBodyVelocities)
// and coordinate accelerations zddot (size n_z). Fills a_WBo and alpha_WB.
void CalcBodyAccelerations(const Model& model, const KinematicsWorkspace& kin,
                           const Eigen::Ref<const Eigen::VectorXd>& zdot,
                           const Eigen::Ref<const Eigen::VectorXd>& zddot, DynamicsWorkspace* ws);

// T from B^T T = M z̈ − Q0 (Eq. 21), solved by a recursive Newton–Euler pass over the tree
// (O(n), no mass matrix): forward for accelerations, backward for joint wrenches. Uses
// ws->external. Requires kin to hold poses and velocities at (z, ż). Does not allocate.
void SolveInverseDynamics(const Model& model, const KinematicsWorkspace& kin,
                          const Eigen::Ref<const Eigen::VectorXd>& zdot,
                          const Eigen::Ref<const Eigen::VectorXd>& zddot, DynamicsWorkspace* ws);

// Names of the components of T: "<root body>_residual_fx … _mz", "<joint>_x/_y/_z" for spherical joints
// (axes of the parent), "<joint>_<axis>" for universal joints, "<joint>" for revolute ones.
std::vector<std::string> EffortNames(const Model& model);

}  // namespace myolive::biomech
