#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/equations_of_motion.h"
#include "server/biomech/inverse_dynamics_derivatives.h"

#include <gtest/gtest.h>

#include <cstdio>

#include <Eigen/LU>
#include <random>

#include "server/biomech/body_parameters.h"
#include "tests/alloc_counter.h"
#include "tests/biomech/simbody_tree.h"
#include "tests/biomech/test_util.h"

namespace myolive::biomech {
namespace {

using testing::DefaultModel;
using testing::RandomPose;

// A scaled subject: random k in [0.85, 1.15], 72 kg.
Model Subject(std::mt19937& rng) {
  Model m = DefaultModel();
  std::uniform_real_distribution<double> kd(0.85, 1.15);
  Eigen::VectorXd k(m.num_scale_factors);
  for (int i = 0; i < k.size(); ++i) k[i] = kd(rng);
  ApplyScaleFactors(k, &m);
  ScaleBodySegmentParameters(72.0, &m);
  return m;
}

struct RandomState {
  Eigen::VectorXd z, zd, zdd;
  std::vector<BodyWrench> ext;
};

RandomState Draw(const Model& m, std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  RandomState s;
  s.z = RandomPose(m, rng);
  s.zd = Eigen::VectorXd::NullaryExpr(m.num_dofs, [&] { return 3.0 * n(rng); });
  s.zdd = Eigen::VectorXd::NullaryExpr(m.num_dofs, [&] { return 30.0 * n(rng); });
  s.ext.resize(m.num_bodies());
  for (const char* foot : {"foot_r", "foot_l"}) {
    BodyWrench& w = s.ext[m.FindBody(foot).value];
    w.f_W = Eigen::Vector3d(100 * n(rng), 100 * n(rng), 400 + 200 * n(rng));
    w.n_WG = Eigen::Vector3d(20 * n(rng), 20 * n(rng), 5 * n(rng));
  }
  return s;
}

Eigen::VectorXd Recursive(const Model& m, const RandomState& s, KinematicsWorkspace* kin,
                          DynamicsWorkspace* dyn) {
  CalcBodyPoses(m, s.z, kin);
  CalcBodyVelocities(m, s.zd, kin);
  dyn->external = s.ext;
  SolveInverseDynamics(m, *kin, s.zd, s.zdd, dyn);
  return dyn->T;
}

double Rel(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

// The independent check of formulation and signs: Simbody's O(n) inverse dynamics on the
// same tree, mapped to T.
TEST(Dynamics, MatchesSimbodyAt200RandomStates) {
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

// Second formulation: the paper's explicit M, Q0 and B (Eqs. 15–21) solved densely.
TEST(Dynamics, RecursiveMatchesExplicitEquationsOfMotion) {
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
TEST(Dynamics, VelocityTransformsMatchFiniteDifferences) {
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
      const Eigen::Vector3d rG = m.bodies[b].p_BCm;
      const Eigen::Vector3d vG = (kp.p_WB[b] + kp.R_WB[b] * rG - km.p_WB[b] - km.R_WB[b] * rG) / (2 * h);
      EXPECT_LT((v.segment<3>(6 * b) - vG).norm(), 1e-6 * (1 + vG.norm()));
      EXPECT_LT((v.segment<3>(6 * b + 3) - kin.R_WB[b].transpose() * kin.w_WB[b]).norm(), 1e-9);
    }
    const Eigen::VectorXd ydot = eom.B * s.zd;
    EXPECT_LT((ydot.head<3>() - kin.v_WBo[0]).norm(), 1e-9);
    EXPECT_LT((ydot.segment<3>(3) - kin.w_WB[0]).norm(), 1e-9);
  }
}

// Power balance: Tᵀẏ + power of the external wrenches = d/dt (kinetic + potential energy),
// along a smooth trajectory, the derivative taken by central differences of the energy.
// The derivatives of T(z, ż, z̈) with the feet's wrenches held fixed about their origins
// (automatic differentiation) against central differences of SolveInverseDynamics, at 200
// random states; and T itself equal to it.
TEST(Dynamics, InverseDynamicsDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(52);
  const Model m = Subject(rng);
  KinematicsWorkspace kin(m);
  DynamicsWorkspace dyn(m);
  const int nz = m.num_dofs;
  double worst_T = 0, worst_z = 0, worst_zd = 0;
  for (int trial = 0; trial < 200; ++trial) {
    RandomState s = Draw(m, rng);
    // The same wrenches about the origins, and back about G at any pose.
    std::vector<OriginWrench> fixed(m.num_bodies());
    CalcBodyPoses(m, s.z, &kin);
    for (int b = 0; b < m.num_bodies(); ++b) {
      const Eigen::Vector3d rG = kin.R_WB[b] * m.bodies[b].p_BCm;
      fixed[b].f_W = s.ext[b].f_W;
      fixed[b].n_WO = s.ext[b].n_WG + rG.cross(s.ext[b].f_W);
    }
    auto T_at = [&](const Eigen::VectorXd& z, const Eigen::VectorXd& zd) {
      RandomState t = s;
      t.z = z, t.zd = zd;
      CalcBodyPoses(m, z, &kin);
      for (int b = 0; b < m.num_bodies(); ++b)
        t.ext[b].n_WG = fixed[b].n_WO - (kin.R_WB[b] * m.bodies[b].p_BCm).cross(fixed[b].f_W);
      return Eigen::VectorXd(Recursive(m, t, &kin, &dyn));
    };
    Eigen::VectorXd T;
    Eigen::MatrixXd dz, dzd;
    CalcInverseDynamicsDerivatives(m, s.z, s.zd, s.zdd, fixed, &T, &dz, &dzd);
    const Eigen::VectorXd T0 = T_at(s.z, s.zd);
    worst_T = std::max(worst_T, Rel(T, T0));
    Eigen::MatrixXd fz(nz, nz), fzd(nz, nz);
    for (int j = 0; j < nz; ++j) {
      const double h = 1e-6;  // the differences' own error goes as h² (2e-5 at h = 1e-5)
      Eigen::VectorXd zp = s.z, zm = s.z, vp = s.zd, vm = s.zd;
      zp[j] += h, zm[j] -= h, vp[j] += 1, vm[j] -= 1;  // T is quadratic in ż: any step is exact
      fz.col(j) = (T_at(zp, s.zd) - T_at(zm, s.zd)) / (2 * h);
      fzd.col(j) = (T_at(s.z, vp) - T_at(s.z, vm)) / 2;
    }
    worst_z = std::max(worst_z, (dz - fz).norm() / fz.norm());
    worst_zd = std::max(worst_zd, (dzd - fzd).norm() / fzd.norm());
  }
  std::printf("T %.1e; ∂T/∂z vs central differences %.1e, ∂T/∂ż %.1e (relative, worst of 200)\n", worst_T,
              worst_z, worst_zd);
  EXPECT_LT(worst_T, 1e-12);
  EXPECT_LT(worst_z, 1e-6);
  EXPECT_LT(worst_zd, 1e-9);
}

TEST(Dynamics, PowerBalance) {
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
      const Eigen::Vector3d vG = kin.v_WBo[b] + kin.w_WB[b].cross(kin.R_WB[b] * m.bodies[b].p_BCm);
      P += s.ext[b].f_W.dot(vG) + s.ext[b].n_WG.dot(kin.w_WB[b]);
    }
    const double h = 1e-4;
    const double dE = (energy(t + h) - energy(t - h)) / (2 * h);
    EXPECT_NEAR(P, dE, 1e-6 * (1 + std::abs(dE))) << "t = " << t;
  }
}

TEST(Dynamics, StandingStillNeedsOnlyTheWeightFromTheGround) {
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

TEST(Dynamics, SolveInverseDynamicsDoesNotAllocate) {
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

TEST(BodyParameters, ScalingRule) {
  Model m = DefaultModel();
  Eigen::VectorXd k = Eigen::VectorXd::Constant(17, 1.1);
  ApplyScaleFactors(k, &m);
  ScaleBodySegmentParameters(0, &m);  // uniform density
  const Body& t = m.body(m.FindBody("thigh_r"));
  EXPECT_NEAR(t.mass, t.mass_ref * 1.331, 1e-12);
  EXPECT_LT((t.I_Bcm - t.I_Bcm_ref * 1.331 * 1.21).norm(), 1e-12);  // m k²
  EXPECT_LT((t.p_BCm - 1.1 * t.p_BCm_ref).norm(), 1e-15);
  ScaleBodySegmentParameters(80, &m);
  EXPECT_NEAR(TotalMass(m), 80, 1e-9);
  // Anisotropic: stretching only along z leaves Izz's share from x and y moments alone.
  Model a = DefaultModel();
  Eigen::VectorXd kz = Eigen::VectorXd::Ones(17);
  kz[2] = 2.0;  // pelvis z (k3)
  ApplyScaleFactors(kz, &a);
  ScaleBodySegmentParameters(0, &a);
  const Body& p = a.body(a.FindBody("pelvis"));
  const Eigen::Vector3d I0 = p.I_Bcm_ref.diagonal();
  const double Sxx = 0.5 * (I0[1] + I0[2] - I0[0]), Syy = 0.5 * (I0[0] + I0[2] - I0[1]),
               Szz = 0.5 * (I0[0] + I0[1] - I0[2]);
  EXPECT_NEAR(p.I_Bcm(2, 2), 2.0 * (Sxx + Syy), 1e-12);
  EXPECT_NEAR(p.I_Bcm(0, 0), 2.0 * (Syy + 4 * Szz), 1e-12);
}

}  // namespace
}  // namespace myolive::biomech
