#include "server/biomech/inverse_dynamics.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cassert>
#include <cmath>

#include "server/biomech/joint_chain.h"

namespace myolive::biomech {

using joint_chain::ChainDofs;
using joint_chain::FollowsParent;
using joint_chain::UniversalBasis;

DynamicsWorkspace::DynamicsWorkspace(const Model& model)
    : a_WBo(model.num_bodies(), Eigen::Vector3d::Zero()),
      alpha_WB(model.num_bodies(), Eigen::Vector3d::Zero()),
      f_WJ(model.num_bodies(), Eigen::Vector3d::Zero()),
      n_WJ(model.num_bodies(), Eigen::Vector3d::Zero()),
      external(model.num_bodies()),
      T(Eigen::VectorXd::Zero(model.num_dofs)) {}

void CalcBodyAccelerations(const Model& model, const KinematicsWorkspace& kin,
                           const Eigen::Ref<const Eigen::VectorXd>& zdot,
                           const Eigen::Ref<const Eigen::VectorXd>& zddot, DynamicsWorkspace* ws) {
  for (int b = 0; b < model.num_bodies(); ++b) {
    const Body& B = model.bodies[b];
    const int P = B.parent;
    // Angular: α = α_base + Σ_j (e_j z̈_j + (ω_frame_j × e_j) ż_j) along the rotation chain,
    // ω_frame_j being the angular velocity of the frame in which e_j is fixed.
    Eigen::Vector3d w = FollowsParent(B) ? kin.w_WB[P] : Eigen::Vector3d::Zero();
    Eigen::Vector3d alpha = FollowsParent(B) ? ws->alpha_WB[P] : Eigen::Vector3d::Zero();
    int chain[3];
    const int n = ChainDofs(B, chain);
    for (int c = 0; c < n; ++c) {
      const int j = chain[c];
      const Eigen::Vector3d e = kin.e_W.col(j);
      alpha += e * zddot[j] + w.cross(e) * zdot[j];
      w += e * zdot[j];
    }
    ws->alpha_WB[b] = alpha;
    if (B.joint == JointType::kFree) {
      ws->a_WBo[b] = zddot.segment<3>(B.first_dof);
    } else if (P < 0) {
      ws->a_WBo[b].setZero();
    } else {
      const Eigen::Vector3d r = kin.p_WB[b] - kin.p_WB[P];
      const Eigen::Vector3d& wP = kin.w_WB[P];
      ws->a_WBo[b] = ws->a_WBo[P] + ws->alpha_WB[P].cross(r) + wP.cross(wP.cross(r));
    }
  }
}

void SolveInverseDynamics(const Model& model, const KinematicsWorkspace& kin,
                          const Eigen::Ref<const Eigen::VectorXd>& zdot,
                          const Eigen::Ref<const Eigen::VectorXd>& zddot, DynamicsWorkspace* ws) {
  assert(zdot.size() == model.num_dofs && zddot.size() == model.num_dofs);
  CalcBodyAccelerations(model, kin, zdot, zddot, ws);
  const int nb = model.num_bodies();
  // Newton–Euler per body: the wrench the joint must apply, about the body origin.
  for (int b = 0; b < nb; ++b) {
    const Body& B = model.bodies[b];
    const Eigen::Matrix3d& R = kin.R_WB[b];
    const Eigen::Vector3d& w = kin.w_WB[b];
    const Eigen::Vector3d& alpha = ws->alpha_WB[b];
    const Eigen::Vector3d r_G = R * B.p_BG;
    const Eigen::Vector3d a_G = ws->a_WBo[b] + alpha.cross(r_G) + w.cross(w.cross(r_G));
    const Eigen::Matrix3d I_W = R * B.I_BG * R.transpose();
    const Eigen::Vector3d F = B.mass * (a_G - model.gravity) - ws->external[b].f_W;
    const Eigen::Vector3d N = I_W * alpha + w.cross(I_W * w) - ws->external[b].n_WG;
    ws->f_WJ[b] = F;
    ws->n_WJ[b] = N + r_G.cross(F);
  }
  // Backward: children's joint wrenches act on the parent with opposite sign.
  for (int b = nb - 1; b >= 0; --b) {
    const int P = model.bodies[b].parent;
    if (P < 0) continue;
    ws->f_WJ[P] += ws->f_WJ[b];
    ws->n_WJ[P] += ws->n_WJ[b] + (kin.p_WB[b] - kin.p_WB[P]).cross(ws->f_WJ[b]);
  }
  for (int b = 0; b < nb; ++b) {
    const Body& B = model.bodies[b];
    const Eigen::Matrix3d& R_WP = B.parent < 0 ? Eigen::Matrix3d::Identity() : kin.R_WB[B.parent];
    double* T = ws->T.data() + B.first_dof;
    switch (B.joint) {
      case JointType::kFree:
        ws->T.segment<3>(B.first_dof) = ws->f_WJ[b];
        ws->T.segment<3>(B.first_dof + 3) = ws->n_WJ[b];
        break;
      case JointType::kSpherical:
        ws->T.segment<3>(B.first_dof) = R_WP.transpose() * ws->n_WJ[b];
        break;
      case JointType::kUniversal: {
        Eigen::Matrix3d U;
        UniversalBasis(B, R_WP, kin.e_W, &U);
        const Eigen::Vector3d c = U.partialPivLu().solve(ws->n_WJ[b]);
        T[0] = c[0];
        T[1] = c[1];
        break;
      }
      case JointType::kRevolute:
        T[0] = kin.e_W.col(B.first_dof).dot(ws->n_WJ[b]);
        break;
    }
  }
}

std::vector<std::string> EffortNames(const Model& model) {
  std::vector<std::string> names;
  auto axis_name = [](const Eigen::Vector3d& a, int i) {
    for (int c = 0; c < 3; ++c)
      if (std::abs(std::abs(a[c]) - 1.0) < 1e-12) return std::string(1, "xyz"[c]);
    std::string s = "a";
    s += std::to_string(i);
    return s;
  };
  for (const Body& B : model.bodies) {
    switch (B.joint) {
      case JointType::kFree:
        for (const char* s : {"fx", "fy", "fz", "mx", "my", "mz"})
          names.push_back(B.name + "_residual_" + s);
        break;
      case JointType::kSpherical:
        for (const char* s : {"x", "y", "z"}) names.push_back(B.joint_name + "_" + s);
        break;
      case JointType::kUniversal:
        for (int i = 0; i < 2; ++i) names.push_back(B.joint_name + "_" + axis_name(B.axis[i], i));
        break;
      case JointType::kRevolute:
        names.push_back(B.joint_name);
        break;
    }
  }
  return names;
}

}  // namespace myolive::biomech
