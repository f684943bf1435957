#include "server/biomech/equations_of_motion.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "tests/biomech/dynamics_states.h"

namespace myolive::biomech {
namespace {

using namespace dynamics_testing;  // random subjects and states

// Second formulation: the paper's explicit M, Q0 and B (Eqs. 15–21) solved densely.
TEST(EquationsOfMotion, RecursiveMatchesExplicitEquationsOfMotion) {
  std::mt19937 rng(99);
  const Model m = Subject(rng);
  KinematicsWorkspace kin(m);
  DynamicsWorkspace dyn(m);
  EquationsOfMotion eom(m);
  for (int trial = 0; trial < 50; ++trial) {
    const RandomState s = Draw(m, rng);
    const Eigen::VectorXd T = Recursive(m, s, &kin, &dyn);
    CalcEquationsOfMotion(m, kin, s.zd, s.ext, &eom);
    const Eigen::VectorXd Te = eom.B.transpose().partialPivLu().solve(eom.M * s.zdd - eom.Q0);
    ASSERT_LT(Rel(T, Te), 1e-9) << "state " << trial;
    // M is symmetric positive definite.
    ASSERT_LT((eom.M - eom.M.transpose()).norm(), 1e-12 * eom.M.norm());
  }
}

// v = R ż and ẏ = B ż against time derivatives of positions: R's rows for the centres of
// gravity and B's rows for the pelvis origin.
TEST(EquationsOfMotion, VelocityTransformsMatchFiniteDifferences) {
  std::mt19937 rng(5);
  const Model m = Subject(rng);
  KinematicsWorkspace kin(m), kp(m), km(m);
  EquationsOfMotion eom(m);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const RandomState s = Draw(m, rng);
    CalcBodyPoses(m, s.z, &kin);
    CalcBodyVelocities(m, s.zd, &kin);
    CalcEquationsOfMotion(m, kin, s.zd, s.ext, &eom);
    CalcBodyPoses(m, s.z + h * s.zd, &kp);
    CalcBodyPoses(m, s.z - h * s.zd, &km);
    const Eigen::VectorXd v = eom.R * s.zd;
    for (int b = 0; b < m.num_bodies(); ++b) {
      const Eigen::Vector3d rG = m.bodies[b].p_BG;
      const Eigen::Vector3d vG = (kp.p_WB[b] + kp.R_WB[b] * rG - km.p_WB[b] - km.R_WB[b] * rG) / (2 * h);
      EXPECT_LT((v.segment<3>(6 * b) - vG).norm(), 1e-6 * (1 + vG.norm()));
      EXPECT_LT((v.segment<3>(6 * b + 3) - kin.R_WB[b].transpose() * kin.w_WB[b]).norm(), 1e-9);
    }
    const Eigen::VectorXd ydot = eom.B * s.zd;
    EXPECT_LT((ydot.head<3>() - kin.v_WBo[0]).norm(), 1e-9);
    EXPECT_LT((ydot.segment<3>(3) - kin.w_WB[0]).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace myolive::biomech
