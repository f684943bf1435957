// Forward kinematics, the marker observation m = h(z) and its exact Jacobians
// (2023 paper Eqs. 4–5, 2025 paper Eqs. 4–7). See notation.h for the layout of z and m.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "server/biomech/model.h"

namespace myolive::biomech {

// Per-frame kinematic quantities, sized once from a model; one per thread.
struct KinematicsWorkspace {
  explicit KinematicsWorkspace(const Model& model);

  std::vector<Eigen::Matrix3d> R_WB;  // per body
  std::vector<Eigen::Vector3d> p_WB;  // per body: origin (proximal joint centre)
  Eigen::Matrix3Xd e_W;               // 3 × n_z: world axis of each coordinate
  std::vector<Eigen::Vector3d> w_WB;  // per body, after CalcBodyVelocities
  std::vector<Eigen::Vector3d> v_WBo; // per body, after CalcBodyVelocities
  Eigen::VectorXd m;                  // 3·n_m: h(z), after CalcMarkerPositions
  // 3·n_m × n_z: ∂m/∂z. Dense storage with a fixed sparsity pattern: entries outside the
  // pattern (coordinates of bodies that are not ancestors of a marker's body) stay zero.
  Eigen::MatrixXd H;

  // Sparsity pattern: the rotational coordinates [first_dof, first_dof + num_dofs) of body
  // `about` move marker `marker` by e_W(j) × (lever − p_WB[about]), where the lever point is the
  // marker itself (lever = -1) or the origin of `lever`, the first body below `about` on the
  // path to the marker whose orientation is absolute (it and its subtree only translate).
  struct Group {
    int marker, about, lever, first_dof, num_dofs;
  };
  std::vector<Group> groups;
};

// R_WB, p_WB and e_W for every body at coordinates z (size n_z). Eqs. (5) and (7).
void CalcBodyPoses(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& z,
                   KinematicsWorkspace* ws);
// m = h(z) from the poses in ws. Eq. (4).
void CalcMarkerPositions(const Model& model, KinematicsWorkspace* ws);
// ws->H = ∂m/∂z from the poses and markers in ws.
void CalcMarkerJacobian(const Model& model, KinematicsWorkspace* ws);
// All three: poses, m and H. Does not allocate.
void CalcObservation(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& z,
                     KinematicsWorkspace* ws);

// The position of a point fixed in `body` (p_B in its frame) and its Jacobian ∂p/∂z (3 × n_z),
// from the poses in ws; the markers' rule (a body whose orientation is absolute only translates
// with its parents' rotations). Does not allocate.
Eigen::Vector3d CalcPointJacobian(const Model& model, const KinematicsWorkspace& ws, int body,
                                  const Eigen::Vector3d& p_B, Eigen::Ref<Eigen::MatrixXd> J);

// ∂m/∂k (3·n_m × n_k) for the scaled observation h_s(z, k) of Eq. (6), evaluated at the poses
// in ws and the reference (unscaled) joint and marker locations of the model.
void CalcMarkerScaleJacobian(const Model& model, const KinematicsWorkspace& ws,
                             Eigen::Ref<Eigen::MatrixXd> dm_dk);

// Body velocities for coordinate rates zdot (size n_z), from the poses in ws:
// w_WB (world angular velocity) and v_WBo (velocity of each body's origin).
void CalcBodyVelocities(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& zdot,
                        KinematicsWorkspace* ws);

// Rz(γ) Ry(β) Rx(α).
Eigen::Matrix3d EulerZYX(double alpha, double beta, double gamma);

}  // namespace myolive::biomech
