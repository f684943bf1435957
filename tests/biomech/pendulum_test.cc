// The double pendulum's closed-form inverse dynamics against our general recursive one on the
// same system built as a model (the lower segment as a free root at point 2, the upper on a
// revolute joint): a second, independent formulation.
#include "drivers/virtual_lab/pendulum.h"

#include <gtest/gtest.h>

#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/kinematics.h"

namespace myolive::vlab {
namespace {

biomech::Model PendulumModel(const PendulumParams& p) {
  biomech::Model m;
  auto rod = [&](double mass) {
    biomech::Body b;
    b.mass = b.mass_ref = mass;
    b.p_BG = b.p_BG_ref = Eigen::Vector3d(0, 0, p.L / 2);
    const double I = mass * p.L * p.L / 12;
    b.I_BG = b.I_BG_ref = Eigen::Vector3d(I, I, 1e-9).asDiagonal();
    return b;
  };
  biomech::Body lower = rod(p.m2);  // origin at point 2, +z towards point 1
  lower.name = "lower", lower.joint = biomech::JointType::kFree, lower.num_dofs = 6;
  biomech::Body upper = rod(p.m1);  // origin at point 1, +z towards point 0
  upper.name = "upper", upper.parent = biomech::BodyIndex(0), upper.joint = biomech::JointType::kRevolute;
  upper.num_dofs = 1, upper.first_dof = 6, upper.axis[0] = Eigen::Vector3d::UnitY();
  upper.p_PJ = upper.p_PJ_ref = Eigen::Vector3d(0, 0, p.L);
  m.bodies = {lower, upper};
  m.num_dofs = 7;
  m.dof_body.assign(6, biomech::BodyIndex(0));
  m.dof_body.push_back(biomech::BodyIndex(1));
  m.dof_names = {"x", "y", "z", "a", "b", "g", "q"};
  m.gravity = Eigen::Vector3d(0, 0, -p.g);
  return m;
}

TEST(Pendulum, ClosedFormMatchesTheRecursiveInverseDynamics) {
  const PendulumParams p;
  const biomech::Model m = PendulumModel(p);
  biomech::KinematicsWorkspace kin(m);
  biomech::DynamicsWorkspace dyn(m);
  double worst = 0;
  for (double t = 0; t < 4; t += 0.0137) {
    const PendulumState s = PendulumAt(p, t);
    // Lower: pitch β = θ2 (its +z along p2→p1); upper: absolute −θ1, relative q = −θ1 − θ2.
    Eigen::VectorXd z = Eigen::VectorXd::Zero(7), zd = z, zdd = z;
    z[4] = s.z[3], zd[4] = s.zd[3], zdd[4] = s.zdd[3];
    z[6] = -s.z[2] - s.z[3], zd[6] = -s.zd[2] - s.zd[3], zdd[6] = -s.zdd[2] - s.zdd[3];
    biomech::CalcBodyPoses(m, z, &kin);
    biomech::CalcBodyVelocities(m, zd, &kin);
    biomech::SolveInverseDynamics(m, kin, zd, zdd, &dyn);
    // Point 2 stays on the ground at the origin; point 0 is where the model puts it.
    ASSERT_LT((kin.p_WB[1] + kin.R_WB[1] * Eigen::Vector3d(0, 0, p.L) -
               Eigen::Vector3d(0, 0, s.z[1])).norm(), 1e-12);
    const Eigen::Vector4d T(-dyn.T[6], dyn.T[0], dyn.T[2], dyn.T[4]);  // τ1 = −(moment on upper)
    worst = std::max(worst, (T - s.T).norm() / s.T.norm());
    ASSERT_LT(std::abs(dyn.T[1]) + std::abs(dyn.T[3]) + std::abs(dyn.T[5]), 1e-9);  // planar
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(Pendulum, StaticBalanceAtRest) {
  PendulumParams p;
  p.Theta = 0;  // straight up, still: the ground carries the weight, no moments
  const PendulumState s = PendulumAt(p, 0.3);
  EXPECT_NEAR(s.T[2], (p.m1 + p.m2) * p.g, 1e-9);
  EXPECT_NEAR(s.T[0], 0, 1e-12);
  EXPECT_NEAR(s.T[1], 0, 1e-12);
  EXPECT_NEAR(s.T[3], 0, 1e-12);
}

}  // namespace
}  // namespace myolive::vlab
