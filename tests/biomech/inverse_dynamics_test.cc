#include "server/biomech/inverse_dynamics.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "server/biomech/equations_of_motion.h"
#include "tests/alloc_counter.h"
#include "tests/biomech/dynamics_states.h"
#include "tests/biomech/simbody_tree.h"

namespace myolive::biomech {
namespace {

using testing::DefaultModel;
using namespace dynamics_testing;  // random subjects and states

// The independent check of formulation and signs: Simbody's O(n) inverse dynamics on the
// same tree, mapped to T.
TEST(InverseDynamics, MatchesSimbodyAt200RandomStates) {
  std::mt19937 rng(2392);
  const Model m = Subject(rng);
  KinematicsWorkspace kin(m);
  DynamicsWorkspace dyn(m);
  testing::SimbodyTree simbody(m);
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const RandomState s = Draw(m, rng);
    const Eigen::VectorXd T = Recursive(m, s, &kin, &dyn);
    const Eigen::VectorXd Ts = simbody.InverseDynamics(kin, dyn, s.z, s.zd, s.zdd, s.ext);
    const double e = Rel(T, Ts);
    worst = std::max(worst, e);
    ASSERT_LT(e, 1e-8) << "state " << trial << "\nours:    " << T.transpose()
                       << "\nsimbody: " << Ts.transpose();
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", worst);
  RecordProperty("worst_relative_error", buf);
  std::printf("worst relative error: %s\n", buf);
}

// Power balance: Tᵀẏ + power of the external wrenches = d/dt (kinetic + potential energy),
// along a smooth trajectory, the derivative taken by central differences of the energy.
TEST(InverseDynamics, PowerBalance) {
  std::mt19937 rng(17);
  const Model m = Subject(rng);
  KinematicsWorkspace kin(m);
  DynamicsWorkspace dyn(m);
  EquationsOfMotion eom(m);
  const RandomState base = Draw(m, rng);
  const Eigen::VectorXd amp = 0.3 * base.zd, freq = Eigen::VectorXd::LinSpaced(m.num_dofs, 1, 4);
  auto state_at = [&](double t, Eigen::VectorXd* z, Eigen::VectorXd* zd, Eigen::VectorXd* zdd) {
    const Eigen::ArrayXd ph = (freq * t).array();
    *z = base.z + (amp.array() * ph.sin()).matrix();
    *zd = (amp.array() * freq.array() * ph.cos()).matrix();
    *zdd = -(amp.array() * freq.array().square() * ph.sin()).matrix();
  };
  auto energy = [&](double t) {
    Eigen::VectorXd z, zd, zdd;
    state_at(t, &z, &zd, &zdd);
    KinematicsWorkspace k(m);
    CalcBodyPoses(m, z, &k);
    CalcBodyVelocities(m, zd, &k);
    return testing::MechanicalEnergy(m, k);
  };
  for (double t : {0.1, 0.7, 1.3}) {
    RandomState s = base;
    state_at(t, &s.z, &s.zd, &s.zdd);
    const Eigen::VectorXd T = Recursive(m, s, &kin, &dyn);
    CalcEquationsOfMotion(m, kin, s.zd, s.ext, &eom);
    double P = T.dot(eom.B * s.zd);
    for (int b = 0; b < m.num_bodies(); ++b) {
      const Eigen::Vector3d vG = kin.v_WBo[b] + kin.w_WB[b].cross(kin.R_WB[b] * m.bodies[b].p_BG);
      P += s.ext[b].f_W.dot(vG) + s.ext[b].n_WG.dot(kin.w_WB[b]);
    }
    const double h = 1e-4;
    const double dE = (energy(t + h) - energy(t - h)) / (2 * h);
    EXPECT_NEAR(P, dE, 1e-6 * (1 + std::abs(dE))) << "t = " << t;
  }
}

TEST(InverseDynamics, StandingStillNeedsOnlyTheWeightFromTheGround) {
  // At rest in the reference pose with the whole weight on the pelvis residual, the residual
  // force is the weight: F = −m_total g.
  Model m = DefaultModel();
  KinematicsWorkspace kin(m);
  DynamicsWorkspace dyn(m);
  RandomState s;
  s.z = Eigen::VectorXd::Zero(m.num_dofs);
  s.zd = s.zdd = s.z;
  s.ext.resize(m.num_bodies());
  const Eigen::VectorXd T = Recursive(m, s, &kin, &dyn);
  EXPECT_NEAR(T[2], 58.1461 * 9.81, 1e-9);
  EXPECT_NEAR(T[0], 0, 1e-12);
}

TEST(InverseDynamics, SolveInverseDynamicsDoesNotAllocate) {
  std::mt19937 rng(1);
  const Model m = Subject(rng);
  KinematicsWorkspace kin(m);
  DynamicsWorkspace dyn(m);
  const RandomState s = Draw(m, rng);
  dyn.external = s.ext;
  testing::CountAllocations count;
  CalcBodyPoses(m, s.z, &kin);
  CalcBodyVelocities(m, s.zd, &kin);
  SolveInverseDynamics(m, kin, s.zd, s.zdd, &dyn);
  EXPECT_EQ(count.count(), 0u);
}

}  // namespace
}  // namespace myolive::biomech
