#include "server/biomech/equations_of_motion.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>

#include "server/biomech/joint_chain.h"

namespace myolive::biomech {

using joint_chain::FollowsParent;
using joint_chain::UniversalBasis;

EquationsOfMotion::EquationsOfMotion(const Model& model)
    : R(Eigen::MatrixXd::Zero(6 * model.num_bodies(), model.num_dofs)),
      M(model.num_dofs, model.num_dofs),
      B(Eigen::MatrixXd::Zero(model.num_dofs, model.num_dofs)),
      Rdot_zdot(6 * model.num_bodies()),
      Q0(model.num_dofs),
      acc(model),
      zero(Eigen::VectorXd::Zero(model.num_dofs)),
      dofs(model.num_bodies()),
      Jang(Eigen::MatrixXd::Zero(3 * model.num_bodies(), model.num_dofs)) {
  int most = 0;
  for (int b = 0; b < model.num_bodies(); ++b) {
    for (int a = b; a >= 0; a = model.bodies[a].parent)
      for (int j = 0; j < model.bodies[a].num_dofs; ++j) dofs[b].push_back(model.bodies[a].first_dof + j);
    most = std::max(most, static_cast<int>(dofs[b].size()));
  }
  Jc.resize(6, most), Jb.resize(3, most), IJb.resize(3, most);
}

namespace {

// Angular-velocity Jacobian of body b (world): ω_WB = J ż, written into rows of `J`.
void AngularJacobian(const Model& model, const KinematicsWorkspace& kin, int b,
                     Eigen::Ref<Eigen::MatrixXd> J) {
  J.setZero();
  for (int a = b;; a = model.bodies[a].parent) {
    const Body& A = model.bodies[a];
    const int first = A.first_dof + (A.joint == JointType::kFree ? 3 : 0);
    for (int j = first; j < A.first_dof + A.num_dofs; ++j) J.col(j) = kin.e_W.col(j);
    if (!FollowsParent(A)) break;
  }
}

}  // namespace

namespace {
// CalcInputMatrix from the bodies' angular Jacobians (world), rows 3b to 3b + 2 of Jang.
void InputMatrix(const Model& model, const KinematicsWorkspace& kin, const Eigen::MatrixXd& Jang, Eigen::MatrixXd* B) {
  const int nz = model.num_dofs;
  B->setZero(nz, nz);
  for (int b = 0; b < model.num_bodies(); ++b) {
    const Body& Bd = model.bodies[b];
    const int row = Bd.first_dof, P = Bd.parent;
    const auto Jc = Jang.middleRows<3>(3 * b);
    if (Bd.joint == JointType::kFree) {
      B->block(row, Bd.first_dof, 3, 3).setIdentity();
      B->middleRows(row + 3, 3) = Jc;
      continue;
    }
    // ω_rel = ω_b − ω_parent (world) along the joint's effort directions U (world axes).
    const Eigen::Matrix3d R_WP = P < 0 ? Eigen::Matrix3d::Identity() : kin.R_WB[P];
    Eigen::Matrix3d U = R_WP;
    int rows = 3;
    if (Bd.joint == JointType::kUniversal) {
      UniversalBasis(Bd, R_WP, kin.e_W, &U);
      rows = 2;
    } else if (Bd.joint == JointType::kRevolute) {
      U.col(0) = kin.e_W.col(Bd.first_dof);
      rows = 1;
    }
    B->middleRows(row, rows).noalias() = U.leftCols(rows).transpose() * Jc;
    if (P >= 0) B->middleRows(row, rows).noalias() -= U.leftCols(rows).transpose() * Jang.middleRows<3>(3 * P);
  }
}
}  // namespace

void CalcInputMatrix(const Model& model, const KinematicsWorkspace& kin, Eigen::MatrixXd* B) {
  Eigen::MatrixXd Jang(3 * model.num_bodies(), model.num_dofs);
  for (int b = 0; b < model.num_bodies(); ++b) AngularJacobian(model, kin, b, Jang.middleRows(3 * b, 3));
  InputMatrix(model, kin, Jang, B);
}

void CalcEquationsOfMotion(const Model& model, const KinematicsWorkspace& kin,
                           const Eigen::Ref<const Eigen::VectorXd>& zdot,
                           const std::vector<BodyWrench>& external, EquationsOfMotion* eom) {
  const int nb = model.num_bodies();
  // Ṙż: the accelerations with z̈ = 0.
  DynamicsWorkspace& acc = eom->acc;
  CalcBodyAccelerations(model, kin, zdot, eom->zero, &acc);
  // M = Rᵀ M̄ R and Q0 = Rᵀ (Q̄ − M̄ Ṙż) (Eq. 17), M̄_i = diag(m I, Ī_G) (Eq. 8), accumulated
  // body by body over the coordinates it moves with (its rows of R as PointJacobian and
  // AngularJacobian give them): M_SS += m J_GᵀJ_G + J̄ᵀ Ī_G J̄ with J̄ = R_WBᵀ J_ω.
  eom->M.setZero();
  eom->Q0.setZero();
  for (int b = 0; b < nb; ++b) {
    const Body& B = model.bodies[b];
    const std::vector<int>& S = eom->dofs[b];
    const int s = static_cast<int>(S.size());
    const Eigen::Matrix3d& R_WB = kin.R_WB[b];
    const Eigen::Vector3d r_G = R_WB * B.p_BG;
    auto JG = eom->Jc.topLeftCorner(3, s);
    auto Jw = eom->Jc.bottomLeftCorner(3, s);
    Eigen::Vector3d lever = kin.p_WB[b] + r_G;  // the point carried rigidly by the rotations met so far
    bool angular = true;                        // still on b's rotation chain
    int c = 0;                                  // S's order: the ancestors' dofs, b first
    for (int a = b; a >= 0; a = model.bodies[a].parent) {
      const Body& A = model.bodies[a];
      int first = A.first_dof;
      if (A.joint == JointType::kFree) {
        JG.middleCols<3>(c).setIdentity();
        Jw.middleCols<3>(c).setZero();
        c += 3, first += 3;
      }
      for (int j = first; j < A.first_dof + A.num_dofs; ++j, ++c) {
        JG.col(c) = kin.e_W.col(j).cross(lever - kin.p_WB[a]);
        if (angular)
          Jw.col(c) = kin.e_W.col(j);
        else
          Jw.col(c).setZero();
      }
      if (!FollowsParent(A)) angular = false;
      // Above an absolute body its subtree only translates: the lever becomes its origin.
      if (HasAbsoluteOrientation(A.joint)) lever = kin.p_WB[a];
    }
    auto Jb = eom->Jb.leftCols(s);
    auto IJb = eom->IJb.leftCols(s);
    Jb.noalias() = R_WB.transpose() * Jw;
    IJb.noalias() = B.I_BG * Jb;
    const Eigen::Vector3d& w = kin.w_WB[b];
    const Eigen::Vector3d& alpha = acc.alpha_WB[b];
    const Eigen::Vector3d Rdz_G = acc.a_WBo[b] + alpha.cross(r_G) + w.cross(w.cross(r_G));
    const Eigen::Vector3d Rdz_w = R_WB.transpose() * alpha;  // d/dt ω̄ = Rᵀ α
    const Eigen::Vector3d w_B = R_WB.transpose() * w;
    // Q̄ − M̄ Ṙż with Q̄ by Eq. (9).
    const Eigen::Vector3d q_G = external[b].f_W + B.mass * (model.gravity - Rdz_G);
    const Eigen::Vector3d q_w = R_WB.transpose() * external[b].n_WG - w_B.cross(B.I_BG * w_B) - B.I_BG * Rdz_w;
    eom->Rdot_zdot.segment<3>(6 * b) = Rdz_G;
    eom->Rdot_zdot.segment<3>(6 * b + 3) = Rdz_w;
    for (int k = 0; k < s; ++k) {
      const int j = S[k];
      eom->R.block<3, 1>(6 * b, j) = JG.col(k);
      eom->R.block<3, 1>(6 * b + 3, j) = Jb.col(k);
      eom->Jang.block<3, 1>(3 * b, j) = Jw.col(k);
      eom->Q0[j] += JG.col(k).dot(q_G) + Jb.col(k).dot(q_w);
      // The body's share m J_GᵀJ_G + J̄ᵀ Ī_G J̄ into M's lower triangle, column by column (as
      // products of the dynamic-sized blocks these tiny sizes cost several times more).
      for (int r = k; r < s; ++r)
        eom->M(std::max(S[r], j), std::min(S[r], j)) += B.mass * JG.col(r).dot(JG.col(k)) + Jb.col(r).dot(IJb.col(k));
    }
  }
  for (int j = 1; j < eom->M.cols(); ++j) eom->M.col(j).head(j) = eom->M.row(j).head(j).transpose();
  InputMatrix(model, kin, eom->Jang, &eom->B);
}

}  // namespace myolive::biomech
