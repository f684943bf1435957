#include "server/biomech/inverse_dynamics_derivatives.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cassert>
#include <unsupported/Eigen/AutoDiff>

#include "server/biomech/euler_zyx.h"
#include "server/biomech/joint_chain.h"

namespace myolive::biomech {

using joint_chain::ChainDofs;
using joint_chain::FollowsParent;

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
    rG[b] = R[b] * B.p_BG.cast<SP>();
    I[b] = R[b] * B.I_BG.cast<SP>() * R[b].transpose();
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
