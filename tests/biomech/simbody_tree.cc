#include "tests/biomech/simbody_tree.h"

#include <Simbody.h>

#include <Eigen/LU>

namespace myolive::testing {

using namespace SimTK;
using biomech::JointType;

namespace {
Vec3 V(const Eigen::Vector3d& v) { return Vec3(v.x(), v.y(), v.z()); }
Eigen::Vector3d E(const Vec3& v) { return {v[0], v[1], v[2]}; }
Mat33 M33(const Eigen::Matrix3d& m) {
  Mat33 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m(i, j);
  return r;
}
// A rotation whose x and y columns are given unit vectors (z = x × y).
Rotation FrameXY(const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
  Eigen::Matrix3d R;
  R << x, y, x.cross(y);
  return Rotation(M33(R));
}
// A rotation whose z column is the given unit axis.
Rotation FrameZ(const Eigen::Vector3d& z) {
  return Rotation(UnitVec3(V(z)), ZAxis);
}
}  // namespace

struct SimbodyTree::Impl {
  const biomech::Model& model;
  MultibodySystem system;
  SimbodyMatterSubsystem matter{system};
  std::vector<MobilizedBody> mobod;
  State state;
  Vector udot, residual;
  Vector_<SpatialVec> forces;

  explicit Impl(const biomech::Model& m) : model(m) {
    for (const biomech::Body& B : model.bodies) {
      const MassProperties mp(B.mass, V(B.p_BG),
                              Inertia(M33(B.I_BG)).shiftFromMassCenter(V(B.p_BG), B.mass));
      const Body::Rigid body(mp);
      MobilizedBody& parent = B.parent < 0 ? matter.updGround() : mobod[B.parent];
      const Vec3 loc = V(B.p_PJ);
      switch (B.joint) {
        case JointType::kFree:
          mobod.push_back(MobilizedBody::Free(parent, Transform(), body, Transform()));
          break;
        case JointType::kSpherical:
          mobod.push_back(MobilizedBody::Ball(parent, Transform(loc), body, Transform()));
          break;
        case JointType::kUniversal: {
          // Simbody: about F's x, then the new y. Ours: about a0 (parent), then a1 (child).
          const Rotation R = FrameXY(B.axis[0], B.axis[1]);
          mobod.push_back(
              MobilizedBody::Universal(parent, Transform(R, loc), body, Transform(R)));
          break;
        }
        case JointType::kRevolute: {
          const Rotation R = FrameZ(B.axis[0]);  // Simbody's pin turns about z
          mobod.push_back(MobilizedBody::Pin(parent, Transform(R, loc), body, Transform(R)));
          break;
        }
      }
    }
    system.realizeTopology();
    state = system.getDefaultState();
  }
};

SimbodyTree::SimbodyTree(const biomech::Model& model) : impl_(new Impl(model)) {}
SimbodyTree::~SimbodyTree() = default;

void SimbodyTree::ResidualOnly() {
  impl_->matter.calcResidualForceIgnoringConstraints(impl_->state, Vector(), impl_->forces,
                                                     impl_->udot, impl_->residual);
}

Eigen::VectorXd SimbodyTree::InverseDynamics(const biomech::KinematicsWorkspace& kin,
                                             const biomech::DynamicsWorkspace& acc,
                                             const Eigen::VectorXd& z, const Eigen::VectorXd& zdot,
                                             const Eigen::VectorXd& zddot,
                                             const std::vector<biomech::BodyWrench>& external) {
  Impl& s = *impl_;
  const biomech::Model& model = s.model;
  State& state = s.state;
  const int nb = model.num_bodies();
  auto rel = [&](int b, const std::vector<Eigen::Vector3d>& v) {  // child − parent
    const int P = model.bodies[b].parent;
    return Eigen::Vector3d(v[b] - (P < 0 ? Eigen::Vector3d::Zero() : v[P]));
  };
  for (int b = 0; b < nb; ++b) {
    const biomech::Body& B = model.bodies[b];
    const Eigen::Matrix3d R_WP = B.parent < 0 ? Eigen::Matrix3d::Identity() : kin.R_WB[B.parent];
    MobilizedBody& mb = s.mobod[b];
    switch (B.joint) {
      case JointType::kFree:
        mb.setQToFitTransform(state, Transform(Rotation(M33(kin.R_WB[b])), V(kin.p_WB[b])));
        mb.setUToFitVelocity(state, SpatialVec(V(kin.w_WB[b]), V(kin.v_WBo[b])));
        break;
      case JointType::kSpherical:
        mb.setQToFitRotation(state, Rotation(M33(R_WP.transpose() * kin.R_WB[b])));
        mb.setUToFitAngularVelocity(state, V(R_WP.transpose() * rel(b, kin.w_WB)));
        break;
      default:  // universal and pin: our coordinates are Simbody's q, u = q̇
        for (int i = 0; i < B.num_dofs; ++i) {
          mb.setOneQ(state, MobilizerQIndex(i), z[B.first_dof + i]);
          mb.setOneU(state, MobilizerUIndex(i), zdot[B.first_dof + i]);
        }
        break;
    }
  }
  s.system.realize(state, Stage::Velocity);
  s.udot.resize(state.getNU());
  s.forces.resize(s.matter.getNumBodies());
  s.forces.setToZero();
  for (int b = 0; b < nb; ++b) {
    const biomech::Body& B = model.bodies[b];
    const int P = B.parent;
    const Eigen::Matrix3d R_WP = P < 0 ? Eigen::Matrix3d::Identity() : kin.R_WB[P];
    const MobilizedBody& mb = s.mobod[b];
    const int u0 = mb.getFirstUIndex(state);
    switch (B.joint) {
      case JointType::kFree:
        for (int i = 0; i < 3; ++i) {
          s.udot[u0 + i] = acc.alpha_WB[b][i];
          s.udot[u0 + 3 + i] = acc.a_WBo[b][i];
        }
        break;
      case JointType::kSpherical: {
        // d/dt (R_WPᵀ ω_rel) = R_WPᵀ (α_rel − ω_P × ω_rel)
        const Eigen::Vector3d w_P = P < 0 ? Eigen::Vector3d::Zero() : kin.w_WB[P];
        const Eigen::Vector3d ud =
            R_WP.transpose() * (rel(b, acc.alpha_WB) - w_P.cross(rel(b, kin.w_WB)));
        for (int i = 0; i < 3; ++i) s.udot[u0 + i] = ud[i];
        break;
      }
      default:
        for (int i = 0; i < B.num_dofs; ++i) s.udot[u0 + i] = zddot[B.first_dof + i];
    }
    // Gravity and the external wrench as one spatial force: moment about the body origin.
    const Eigen::Vector3d r_G = kin.R_WB[b] * B.p_BG;
    const Eigen::Vector3d f = B.mass * model.gravity + external[b].f_W;
    const Eigen::Vector3d n = r_G.cross(f) + external[b].n_WG;
    s.forces[mb.getMobilizedBodyIndex()] = SpatialVec(V(n), V(f));
  }
  ResidualOnly();
  Eigen::VectorXd T(model.num_dofs);
  for (int b = 0; b < nb; ++b) {
    const biomech::Body& B = model.bodies[b];
    const int u0 = s.mobod[b].getFirstUIndex(state);
    double* t = T.data() + B.first_dof;
    switch (B.joint) {
      case JointType::kFree:  // Simbody: [moment about the origin; force], ground axes
        for (int i = 0; i < 3; ++i) {
          t[i] = s.residual[u0 + 3 + i];
          t[3 + i] = s.residual[u0 + i];
        }
        break;
      case JointType::kUniversal: {
        // Simbody's forces are the moment's projections on the joint axes e0, e1:
        // f_i = Σ_k T_k (u_k · e_i), u_k the reference-pose axes in the parent frame.
        const Eigen::Matrix3d R_WP = kin.R_WB[B.parent];
        Eigen::Matrix2d G;
        for (int i = 0; i < 2; ++i)
          for (int k = 0; k < 2; ++k)
            G(i, k) = (R_WP * B.axis[k]).dot(kin.e_W.col(B.first_dof + i));
        const Eigen::Vector2d Tk =
            G.lu().solve(Eigen::Vector2d(s.residual[u0], s.residual[u0 + 1]));
        t[0] = Tk[0];
        t[1] = Tk[1];
        break;
      }
      default:  // Ball: moment in the parent (F) frame; Pin: about the axis
        for (int i = 0; i < B.num_dofs; ++i) t[i] = s.residual[u0 + i];
    }
  }
  return T;
}

}  // namespace myolive::testing
