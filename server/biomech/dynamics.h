// Inverse dynamics in the coordinates z (2023 paper, sections 2.3.3–2.3.4, Eqs. 7–21).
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
// body's centre of gravity, both in world axes.
#pragma once

#include <Eigen/Core>
#include <memory>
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

// The paper's explicit terms (section 2.3.3), for EKF-D and as a second formulation:
//   v = R ż with v_i = [ṙ_Gi (world); ω̄_i (body axes)]  (Eqs. 7, 12),  R: 6·n_b × n_z
//   Rdot_zdot = Ṙ ż (Eq. 13), M̄ block diagonal (Eq. 8), Q̄ (Eq. 9, with ws.external),
//   M = Rᵀ M̄ R, Q0 = Rᵀ (Q̄ − M̄ Ṙ ż) (Eq. 17), and B with ẏ = B ż (Eq. 20).
struct EquationsOfMotion {
  explicit EquationsOfMotion(const Model& model);
  Eigen::MatrixXd R, M, B;
  Eigen::VectorXd Rdot_zdot, Q0;
  // Workspace: CalcEquationsOfMotion does not allocate. Per body, the coordinates its velocity
  // depends on (its own and its ancestors', from the body to the root): R's structurally
  // non-zero columns, over which M and Q0 are accumulated body by body.
  DynamicsWorkspace acc;
  Eigen::VectorXd zero;
  std::vector<std::vector<int>> dofs;
  Eigen::MatrixXd Jang;  // the bodies' angular-velocity Jacobians (world), 3 rows each
  Eigen::Matrix<double, 6, Eigen::Dynamic> Jc;  // one body's [ṙ_G; ω] Jacobian over its dofs
  Eigen::Matrix3Xd Jb, IJb;                     // ω̄'s (body axes) and Ī_G times it
};
void CalcEquationsOfMotion(const Model& model, const KinematicsWorkspace& kin,
                           const Eigen::Ref<const Eigen::VectorXd>& zdot,
                           const std::vector<BodyWrench>& external, EquationsOfMotion* eom);

// ẏ = B ż: the Cartesian velocities power-conjugate to T.
void CalcInputMatrix(const Model& model, const KinematicsWorkspace& kin, Eigen::MatrixXd* B);

// Names of the components of T: "<root body>_residual_fx … _mz", "<joint>_x/_y/_z" for spherical joints
// (axes of the parent), "<joint>_<axis>" for universal joints, "<joint>" for revolute ones.
std::vector<std::string> EffortNames(const Model& model);

}  // namespace myolive::biomech

namespace myolive::biomech {

// An external wrench held fixed in the world while the pose changes: a force and its moment
// about the body's origin, world axes (the EKF-D's feet: the ground's wrench about the ankle).
struct OriginWrench {
  Eigen::Vector3d f_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_WO = Eigen::Vector3d::Zero();
};

// The inverse dynamics' efforts T(z, ż, z̈) (SolveInverseDynamics, with `external` per body,
// empty: none) and their exact derivatives ∂T/∂z and ∂T/∂ż at fixed z̈ and external wrenches,
// by forward-mode automatic differentiation of the same recursion (8 tangent directions per
// pass). T is quadratic in ż, so ∂T/∂ż could also be had from central differences
// exactly; ∂T/∂z could not. Allocates its workspace; InverseDynamicsDerivatives keeps one.
void CalcInverseDynamicsDerivatives(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& z,
                                    const Eigen::Ref<const Eigen::VectorXd>& zdot,
                                    const Eigen::Ref<const Eigen::VectorXd>& zddot,
                                    const std::vector<OriginWrench>& external, Eigen::VectorXd* T,
                                    Eigen::MatrixXd* dT_dz, Eigen::MatrixXd* dT_dzdot);

// CalcInverseDynamicsDerivatives with its workspace (the dual numbers): Calc allocates nothing
// once the outputs have their sizes (the EKF-D's linearization, every frame). Not thread-safe.
class InverseDynamicsDerivatives {
 public:
  explicit InverseDynamicsDerivatives(const Model& model);  // holds a reference
  ~InverseDynamicsDerivatives();
  void Calc(const Eigen::Ref<const Eigen::VectorXd>& z, const Eigen::Ref<const Eigen::VectorXd>& zdot,
            const Eigen::Ref<const Eigen::VectorXd>& zddot, const std::vector<OriginWrench>& external,
            Eigen::VectorXd* T, Eigen::MatrixXd* dT_dz, Eigen::MatrixXd* dT_dzdot);

 private:
  struct Impl;
  const Model& model_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace myolive::biomech
