#include "server/biomech/kinematics.h"

#include <Eigen/Geometry>
#include <cassert>
#include <cmath>

#include "server/biomech/euler_zyx.h"

namespace myolive::biomech {

namespace {

// First rotational coordinate of a body and how many it has.
int FirstRotDof(const Body& b) { return b.first_dof + (b.joint == JointType::kFree ? 3 : 0); }
int NumRotDofs(const Body& b) { return b.num_dofs - (b.joint == JointType::kFree ? 3 : 0); }

}  // namespace

Eigen::Matrix3d EulerZYX(double alpha, double beta, double gamma) {
  const double q[3] = {alpha, beta, gamma};
  Eigen::Matrix3d R;
  EulerZYXWithAxes(q, &R, static_cast<Eigen::Matrix3Xd*>(nullptr), 0);
  return R;
}

KinematicsWorkspace::KinematicsWorkspace(const Model& model)
    : R_WB(model.num_bodies(), Eigen::Matrix3d::Identity()),
      p_WB(model.num_bodies(), Eigen::Vector3d::Zero()),
      e_W(Eigen::Matrix3Xd::Zero(3, model.num_dofs)),
      w_WB(model.num_bodies(), Eigen::Vector3d::Zero()),
      v_WBo(model.num_bodies(), Eigen::Vector3d::Zero()),
      m(Eigen::VectorXd::Zero(3 * model.num_markers())),
      H(Eigen::MatrixXd::Zero(3 * model.num_markers(), model.num_dofs)) {
  for (int i = 0; i < model.num_markers(); ++i) {
    const int b = model.markers[i].body;
    // Path from the root down to b.
    std::vector<int> path;
    for (int a = b; a >= 0; a = model.bodies[a].parent) path.insert(path.begin(), a);
    for (size_t ia = 0; ia < path.size(); ++ia) {
      const Body& A = model.bodies[path[ia]];
      if (A.joint == JointType::kFree) {  // translations: constant identity columns
        for (int r = 0; r < 3; ++r) H(3 * i + r, A.first_dof + r) = 1.0;
      }
      int lever = -1;
      bool zero_lever = true;  // p_WC − p_WA is zero for every pose (all joint offsets zero)
      for (size_t ic = ia + 1; ic < path.size(); ++ic) {
        const Body& C = model.bodies[path[ic]];
        zero_lever = zero_lever && C.p_PJ_ref.isZero(0.0);
        if (HasAbsoluteOrientation(C.joint)) {
          lever = path[ic];
          break;
        }
      }
      if (lever >= 0 && zero_lever) continue;  // structurally zero block
      if (NumRotDofs(A) > 0)
        groups.push_back({i, path[ia], lever, FirstRotDof(A), NumRotDofs(A)});
    }
  }
}

void CalcBodyPoses(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& z,
                   KinematicsWorkspace* ws) {
  assert(z.size() == model.num_dofs);
  for (int b = 0; b < model.num_bodies(); ++b) {
    const Body& B = model.bodies[b];
    const double* q = z.data() + B.first_dof;
    const bool root = B.parent < 0;
    const Eigen::Matrix3d& R_WP = root ? Eigen::Matrix3d::Identity() : ws->R_WB[B.parent];
    Eigen::Matrix3d& R_WB = ws->R_WB[b];
    Eigen::Vector3d& p_WB = ws->p_WB[b];
    if (B.joint == JointType::kFree) {
      p_WB << q[0], q[1], q[2];
      ws->e_W.col(B.first_dof) = Eigen::Vector3d::UnitX();
      ws->e_W.col(B.first_dof + 1) = Eigen::Vector3d::UnitY();
      ws->e_W.col(B.first_dof + 2) = Eigen::Vector3d::UnitZ();
      EulerZYXWithAxes(q + 3, &R_WB, &ws->e_W, B.first_dof + 3);
      continue;
    }
    p_WB = root ? B.p_PJ : Eigen::Vector3d(ws->p_WB[B.parent] + R_WP * B.p_PJ);  // Eq. (5)
    switch (B.joint) {
      case JointType::kSpherical:
        EulerZYXWithAxes(q, &R_WB, &ws->e_W, B.first_dof);  // Eq. (7), 2025 paper
        break;
      case JointType::kUniversal: {
        ws->e_W.col(B.first_dof) = R_WP * B.axis[0];
        const Eigen::Matrix3d R_W1 = R_WP * Eigen::AngleAxisd(q[0], B.axis[0]).toRotationMatrix();
        ws->e_W.col(B.first_dof + 1) = R_W1 * B.axis[1];
        R_WB = R_W1 * Eigen::AngleAxisd(q[1], B.axis[1]).toRotationMatrix();
        break;
      }
      case JointType::kRevolute:
        ws->e_W.col(B.first_dof) = R_WP * B.axis[0];
        R_WB = R_WP * Eigen::AngleAxisd(q[0], B.axis[0]).toRotationMatrix();
        break;
      case JointType::kFree:
        break;
    }
  }
}

void CalcMarkerPositions(const Model& model, KinematicsWorkspace* ws) {
  for (int i = 0; i < model.num_markers(); ++i) {
    const Marker& M = model.markers[i];
    ws->m.segment<3>(3 * i) = ws->p_WB[M.body] + ws->R_WB[M.body] * M.p_BM;  // Eq. (4)
  }
}

void CalcMarkerJacobian(const Model& /*model*/, KinematicsWorkspace* ws) {
  for (const auto& g : ws->groups) {
    const Eigen::Vector3d lever =
        (g.lever < 0 ? Eigen::Vector3d(ws->m.segment<3>(3 * g.marker)) : ws->p_WB[g.lever]) -
        ws->p_WB[g.about];
    for (int j = g.first_dof; j < g.first_dof + g.num_dofs; ++j)
      ws->H.block<3, 1>(3 * g.marker, j) = ws->e_W.col(j).cross(lever);
  }
}

Eigen::Vector3d CalcPointJacobian(const Model& model, const KinematicsWorkspace& ws, int body,
                                  const Eigen::Vector3d& p_B, Eigen::Ref<Eigen::MatrixXd> J) {
  assert(J.rows() == 3 && J.cols() == model.num_dofs);
  const Eigen::Vector3d p = ws.p_WB[body] + ws.R_WB[body] * p_B;
  J.setZero();
  int lever = -1;  // walking up: the nearest body below with an absolute orientation
  for (int a = body; a >= 0; a = model.bodies[a].parent) {
    const Body& A = model.bodies[a];
    if (A.joint == JointType::kFree) J.middleCols<3>(A.first_dof).setIdentity();
    const Eigen::Vector3d arm = (lever < 0 ? p : ws.p_WB[lever]) - ws.p_WB[a];
    for (int j = FirstRotDof(A); j < FirstRotDof(A) + NumRotDofs(A); ++j) J.col(j) = ws.e_W.col(j).cross(arm);
    if (HasAbsoluteOrientation(A.joint)) lever = a;
  }
  return p;
}

void CalcObservation(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& z,
                     KinematicsWorkspace* ws) {
  CalcBodyPoses(model, z, ws);
  CalcMarkerPositions(model, ws);
  CalcMarkerJacobian(model, ws);
}

void CalcMarkerScaleJacobian(const Model& model, const KinematicsWorkspace& ws,
                             Eigen::Ref<Eigen::MatrixXd> dm_dk) {
  assert(dm_dk.rows() == 3 * model.num_markers() && dm_dk.cols() == model.num_scale_factors);
  dm_dk.setZero();
  // Adds ∂(R_WX diag(k_X) v_ref)/∂k for a body-fixed reference vector v_ref of body X.
  auto add = [&](int i, int X, const Eigen::Vector3d& v_ref) {
    const Body& BX = model.bodies[X];
    for (int axis = 0; axis < 3; ++axis) {
      const ScaleAxis& s = BX.scale[axis];
      for (int f = 0; f < s.count; ++f)
        dm_dk.block<3, 1>(3 * i, s.factor[f]) +=
            ws.R_WB[X].col(axis) * (v_ref[axis] / s.count);
    }
  };
  for (int i = 0; i < model.num_markers(); ++i) {
    const Marker& M = model.markers[i];
    add(i, M.body, M.p_BM_ref);
    for (int c = M.body; model.bodies[c].parent >= 0; c = model.bodies[c].parent)
      add(i, model.bodies[c].parent, model.bodies[c].p_PJ_ref);
  }
}

void CalcBodyVelocities(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& zdot,
                        KinematicsWorkspace* ws) {
  assert(zdot.size() == model.num_dofs);
  for (int b = 0; b < model.num_bodies(); ++b) {
    const Body& B = model.bodies[b];
    const int P = B.parent;
    Eigen::Vector3d w = (HasAbsoluteOrientation(B.joint) || P < 0)
                            ? Eigen::Vector3d::Zero()
                            : Eigen::Vector3d(ws->w_WB[P]);
    for (int j = FirstRotDof(B); j < B.first_dof + B.num_dofs; ++j) w += ws->e_W.col(j) * zdot[j];
    ws->w_WB[b] = w;
    if (B.joint == JointType::kFree)
      ws->v_WBo[b] = zdot.segment<3>(B.first_dof);
    else if (P < 0)
      ws->v_WBo[b].setZero();
    else
      ws->v_WBo[b] = ws->v_WBo[P] + ws->w_WB[P].cross(ws->p_WB[b] - ws->p_WB[P]);
  }
}

}  // namespace myolive::biomech
