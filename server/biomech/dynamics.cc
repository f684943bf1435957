#include "server/biomech/dynamics.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cassert>
#include <unsupported/Eigen/AutoDiff>

#include "server/biomech/euler_zyx.h"

namespace myolive::biomech {

namespace {

// Rotational coordinates of a body in the order of its rotation chain from the parent
// (or world) frame outwards: Rz(γ)Ry(β)Rx(α) applies γ first, so [γ, β, α].
int ChainDofs(const Body& B, int out[3]) {
  switch (B.joint) {
    case JointType::kFree:
      out[0] = B.first_dof + 5, out[1] = B.first_dof + 4, out[2] = B.first_dof + 3;
      return 3;
    case JointType::kSpherical:
      out[0] = B.first_dof + 2, out[1] = B.first_dof + 1, out[2] = B.first_dof;
      return 3;
    case JointType::kUniversal:
      out[0] = B.first_dof, out[1] = B.first_dof + 1;
      return 2;
    case JointType::kRevolute:
      out[0] = B.first_dof;
      return 1;
  }
  return 0;
}

bool FollowsParent(const Body& B) { return !HasAbsoluteOrientation(B.joint) && B.parent >= 0; }

// Reference-pose directions of a universal joint's axes in the parent frame: u0 = a0,
// u1 = a1 (both frames coincide at q = 0).
void UniversalBasis(const Body& B, const Eigen::Matrix3d& R_WP, const Eigen::Matrix3Xd& e_W,
                    Eigen::Matrix3d* U) {
  U->col(0) = R_WP * B.axis[0];
  U->col(1) = R_WP * B.axis[1];
  U->col(2) = e_W.col(B.first_dof).cross(e_W.col(B.first_dof + 1));
}

}  // namespace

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
    const Eigen::Vector3d r_G = R * B.p_BCm;
    const Eigen::Vector3d a_G = ws->a_WBo[b] + alpha.cross(r_G) + w.cross(w.cross(r_G));
    const Eigen::Matrix3d I_W = R * B.I_Bcm * R.transpose();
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
    const Eigen::Vector3d r_G = R_WB * B.p_BCm;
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
    IJb.noalias() = B.I_Bcm * Jb;
    const Eigen::Vector3d& w = kin.w_WB[b];
    const Eigen::Vector3d& alpha = acc.alpha_WB[b];
    const Eigen::Vector3d Rdz_G = acc.a_WBo[b] + alpha.cross(r_G) + w.cross(w.cross(r_G));
    const Eigen::Vector3d Rdz_w = R_WB.transpose() * alpha;  // d/dt ω̄ = Rᵀ α
    const Eigen::Vector3d w_B = R_WB.transpose() * w;
    // Q̄ − M̄ Ṙż with Q̄ by Eq. (9).
    const Eigen::Vector3d q_G = external[b].f_W + B.mass * (model.gravity - Rdz_G);
    const Eigen::Vector3d q_w = R_WB.transpose() * external[b].n_WG - w_B.cross(B.I_Bcm * w_B) - B.I_Bcm * Rdz_w;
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

// ---- Derivatives of the inverse dynamics (forward-mode automatic differentiation) ----------

namespace {

// kLanes tangent directions at once: value and derivatives.
constexpr int kLanes = 8;
using Dual = Eigen::AutoDiffScalar<Eigen::Matrix<double, kLanes, 1>>;
template <class S>
using V3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using M3 = Eigen::Matrix<S, 3, 3>;

template <class S>
M3<S> AxisRotation(const Eigen::Vector3d& a, const S& q) {  // Rodrigues, unit axis a
  using std::cos;
  using std::sin;
  M3<S> K;
  K << S(0), S(-a.z()), S(a.y()), S(a.z()), S(0), S(-a.x()), S(-a.y()), S(a.x()), S(0);
  return M3<S>::Identity() + sin(q) * K + (S(1) - cos(q)) * (K * K);
}

// The poses (CalcBodyPoses) over scalars SP: rotations, origins, the joints' axes (world), and
// per body its centre of gravity's offset and inertia about it, world axes.
template <class SP>
struct PosesOver {
  explicit PosesOver(const Model& model)
      : R(model.num_bodies()), I(R.size()), p(R.size()), rG(R.size()), e(3, model.num_dofs) {}
  std::vector<M3<SP>> R, I;
  std::vector<V3<SP>> p, rG;
  Eigen::Matrix<SP, 3, Eigen::Dynamic> e;
};

template <class SP>
[[gnu::flatten]] void PosesOverScalars(const Model& model, const SP* z, PosesOver<SP>* ws) {
  auto& [R, I, p, rG, e] = *ws;
  for (int b = 0; b < model.num_bodies(); ++b) {
    const Body& B = model.bodies[b];
    const SP* q = z + B.first_dof;
    const int P = B.parent;
    const M3<SP> R_WP = P < 0 ? M3<SP>(M3<SP>::Identity()) : R[P];
    if (B.joint == JointType::kFree) {
      p[b] << q[0], q[1], q[2];
      for (int k = 0; k < 3; ++k) e.col(B.first_dof + k) = Eigen::Vector3d::Unit(k).cast<SP>();
      EulerZYXWithAxes(q + 3, &R[b], &e, B.first_dof + 3);
    } else {
      p[b] = P < 0 ? V3<SP>(B.p_PJ.cast<SP>()) : V3<SP>(p[P] + R_WP * B.p_PJ.cast<SP>());
      switch (B.joint) {
        case JointType::kSpherical:
          EulerZYXWithAxes(q, &R[b], &e, B.first_dof);
          break;
        case JointType::kUniversal: {
          e.col(B.first_dof) = R_WP * B.axis[0].cast<SP>();
          const M3<SP> R_W1 = R_WP * AxisRotation(B.axis[0], q[0]);
          e.col(B.first_dof + 1) = R_W1 * B.axis[1].cast<SP>();
          R[b] = R_W1 * AxisRotation(B.axis[1], q[1]);
          break;
        }
        case JointType::kRevolute:
          e.col(B.first_dof) = R_WP * B.axis[0].cast<SP>();
          R[b] = R_WP * AxisRotation(B.axis[0], q[0]);
          break;
        case JointType::kFree:
          break;
      }
    }
    rG[b] = R[b] * B.p_BCm.cast<SP>();
    I[b] = R[b] * B.I_Bcm.cast<SP>() * R[b].transpose();
  }
}

template <class S>
struct RecursionOver {
  explicit RecursionOver(const Model& model)
      : w(model.num_bodies()), al(w.size()), a(w.size()), f(w.size()), n(w.size()) {}
  std::vector<V3<S>> w, al, a, f, n;
};

// SolveInverseDynamics (with CalcBodyVelocities, CalcBodyAccelerations) at the poses `ps` over
// scalars S (SP = S, or double when only the velocities carry derivatives), the external
// wrenches about the bodies' origins.
template <class SP, class S>
[[gnu::flatten]] void InverseDynamicsOver(const Model& model, const PosesOver<SP>& ps, const S* zd, const double* zdd,
                         const std::vector<OriginWrench>& external, RecursionOver<S>* ws, S* T) {
  const int nb = model.num_bodies();
  const auto& [R, I, p, rG, e] = ps;
  auto& [w, al, a, f, n] = *ws;
  for (int b = 0; b < nb; ++b) {
    const Body& B = model.bodies[b];
    const int P = B.parent;
    // Velocity and acceleration along the rotation chain (CalcBodyAccelerations).
    V3<S> wb = FollowsParent(B) ? w[P] : V3<S>::Zero();
    V3<S> ab = FollowsParent(B) ? al[P] : V3<S>::Zero();
    int chain[3];
    const int nc = ChainDofs(B, chain);
    for (int c = 0; c < nc; ++c) {
      const int j = chain[c];
      const V3<SP> ej = e.col(j);
      ab += ej * zdd[j] + wb.cross(ej) * zd[j];
      wb += ej * zd[j];
    }
    w[b] = wb, al[b] = ab;
    if (B.joint == JointType::kFree) {
      a[b] << S(zdd[B.first_dof]), S(zdd[B.first_dof + 1]), S(zdd[B.first_dof + 2]);
    } else if (P < 0) {
      a[b].setZero();
    } else {
      const V3<SP> r = p[b] - p[P];
      a[b] = a[P] + al[P].cross(r) + w[P].cross(w[P].cross(r));
    }
    // Newton–Euler: the wrench the joint applies, about the body's origin.
    const V3<S> aG = a[b] + al[b].cross(rG[b]) + w[b].cross(w[b].cross(rG[b]));
    V3<S> F = B.mass * (aG - model.gravity);
    V3<S> N = I[b] * al[b] + w[b].cross(I[b] * w[b]);
    if (!external.empty()) {
      F -= external[b].f_W;
      N -= external[b].n_WO - rG[b].cross(external[b].f_W);  // the moment about G
    }
    f[b] = F;
    n[b] = N + rG[b].cross(F);
  }
  for (int b = nb - 1; b >= 0; --b) {
    const int P = model.bodies[b].parent;
    if (P < 0) continue;
    f[P] += f[b];
    n[P] += n[b] + (p[b] - p[P]).cross(f[b]);
  }
  for (int b = 0; b < nb; ++b) {
    const Body& B = model.bodies[b];
    const M3<SP> R_WP = B.parent < 0 ? M3<SP>(M3<SP>::Identity()) : R[B.parent];
    S* t = T + B.first_dof;
    switch (B.joint) {
      case JointType::kFree:
        for (int k = 0; k < 3; ++k) t[k] = f[b][k], t[3 + k] = n[b][k];
        break;
      case JointType::kSpherical: {
        const V3<S> c = R_WP.transpose() * n[b];
        for (int k = 0; k < 3; ++k) t[k] = c[k];
        break;
      }
      case JointType::kUniversal: {
        M3<SP> U;
        U.col(0) = R_WP * B.axis[0].cast<SP>();
        U.col(1) = R_WP * B.axis[1].cast<SP>();
        U.col(2) = e.col(B.first_dof).cross(e.col(B.first_dof + 1));
        const V3<S> c = U.inverse() * n[b];
        t[0] = c[0], t[1] = c[1];
        break;
      }
      case JointType::kRevolute:
        t[0] = e.col(B.first_dof).dot(n[b]);
        break;
    }
  }
}

}  // namespace

struct InverseDynamicsDerivatives::Impl {
  explicit Impl(const Model& model)
      : zs(model.num_dofs), vs(zs.size()), ts(zs.size()), poses(model), poses0(model), ws(model) {}
  std::vector<Dual> zs, vs, ts;
  PosesOver<Dual> poses;
  PosesOver<double> poses0;
  RecursionOver<Dual> ws;
};

InverseDynamicsDerivatives::InverseDynamicsDerivatives(const Model& model)
    : model_(model), impl_(std::make_unique<Impl>(model)) {}
InverseDynamicsDerivatives::~InverseDynamicsDerivatives() = default;

void InverseDynamicsDerivatives::Calc(const Eigen::Ref<const Eigen::VectorXd>& z,
                                      const Eigen::Ref<const Eigen::VectorXd>& zdot,
                                      const Eigen::Ref<const Eigen::VectorXd>& zddot,
                                      const std::vector<OriginWrench>& external, Eigen::VectorXd* T,
                                      Eigen::MatrixXd* dT_dz, Eigen::MatrixXd* dT_dzdot) {
  const Model& model = model_;
  const int nz = model.num_dofs;
  assert(z.size() == nz && zdot.size() == nz && zddot.size() == nz);
  assert(external.empty() || static_cast<int>(external.size()) == model.num_bodies());
  // ∂/∂z: everything over duals. ∂/∂ż: the poses do not depend on ż, so they are computed
  // once in doubles and only the velocities' recursion carries derivatives.
  auto& [zs, vs, ts, poses, poses0, ws] = *impl_;
  using Lanes = Eigen::Matrix<double, kLanes, 1>;
  for (int i = 0; i < nz; ++i) {
    zs[i] = Dual(z[i], Lanes::Zero());
    vs[i] = Dual(zdot[i], Lanes::Zero());
  }
  PosesOverScalars(model, z.data(), &poses0);
  T->resize(nz);
  dT_dz->resize(nz, nz);
  dT_dzdot->resize(nz, nz);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Dual>& x = pass == 0 ? zs : vs;
    Eigen::MatrixXd& out = pass == 0 ? *dT_dz : *dT_dzdot;
    for (int j0 = 0; j0 < nz; j0 += kLanes) {
      const int lanes = std::min(kLanes, nz - j0);
      for (int l = 0; l < lanes; ++l) x[j0 + l].derivatives()[l] = 1;
      if (pass == 0) {
        PosesOverScalars(model, zs.data(), &poses);
        InverseDynamicsOver(model, poses, vs.data(), zddot.data(), external, &ws, ts.data());
      } else {
        InverseDynamicsOver(model, poses0, vs.data(), zddot.data(), external, &ws, ts.data());
      }
      for (int l = 0; l < lanes; ++l) x[j0 + l].derivatives()[l] = 0;
      for (int i = 0; i < nz; ++i) out.row(i).segment(j0, lanes) = ts[i].derivatives().head(lanes).transpose();
    }
  }
  for (int i = 0; i < nz; ++i) (*T)[i] = ts[i].value();
}

void CalcInverseDynamicsDerivatives(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& z,
                                    const Eigen::Ref<const Eigen::VectorXd>& zdot,
                                    const Eigen::Ref<const Eigen::VectorXd>& zddot,
                                    const std::vector<OriginWrench>& external, Eigen::VectorXd* T,
                                    Eigen::MatrixXd* dT_dz, Eigen::MatrixXd* dT_dzdot) {
  InverseDynamicsDerivatives(model).Calc(z, zdot, zddot, external, T, dT_dz, dT_dzdot);
}

}  // namespace myolive::biomech
