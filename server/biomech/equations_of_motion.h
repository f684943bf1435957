// The equations of motion in the coordinates z, term by term as the 2023 paper writes them
// (section 2.3.3, Eqs. 7–20): for the EKF-D and as a second formulation of the inverse dynamics
// (inverse_dynamics.h, whose effort layout B maps to).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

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

}  // namespace myolive::biomech
