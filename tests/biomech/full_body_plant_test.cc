// The full body as an EKF-D plant: its forward dynamics (the paper's explicit M, Q₀, B and a
// Cholesky solve) inverted by the recursive Newton–Euler inverse dynamics at random states, with
// the feet's reactions as states; ∂z̈/∂T against differences (z̈ is affine in T), and the full
// F_k's ∂z̈/∂z, ∂z̈/∂ż against central differences.
#include "server/biomech/full_body_plant.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/biomech/test_util.h"

namespace myolive::biomech {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct State {
  VectorXd z, zd, T;
};

State Draw(const Model& m, const FullBodyPlant& plant, std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  State s{testing::RandomPose(m, rng), VectorXd(m.num_dofs), VectorXd(plant.num_efforts())};
  for (int i = 0; i < m.num_dofs; ++i) s.zd[i] = n(rng);
  for (int i = 0; i < plant.num_efforts(); ++i) s.T[i] = (i < m.num_dofs - 6 ? 30 : 300) * n(rng);
  return s;
}

TEST(FullBodyPlant, RecursiveInverseDynamicsRecoversTheEfforts) {
  const Model& m = testing::DefaultModel();
  const FullBodyPlant plant(m);
  ASSERT_EQ(plant.num_efforts(), m.num_dofs - 6 + 12);
  std::mt19937 rng(3);
  KinematicsWorkspace kin(m);
  DynamicsWorkspace dyn(m);
  double worst = 0;
  for (int k = 0; k < 100; ++k) {
    const State s = Draw(m, plant, rng);
    VectorXd zdd(m.num_dofs);
    plant.Accelerations(s.z, s.zd, s.T, zdd);
    CalcBodyPoses(m, s.z, &kin);
    CalcBodyVelocities(m, s.zd, &kin);
    dyn.external = plant.external();
    SolveInverseDynamics(m, kin, s.zd, zdd, &dyn);
    const double scale = 1 + s.T.head(m.num_dofs - 6).norm();
    worst = std::max(worst, (dyn.T.tail(m.num_dofs - 6) - s.T.head(m.num_dofs - 6)).norm() / scale);
    EXPECT_LT(dyn.T.head<6>().norm() / scale, 1e-9);  // no residual on the root
    EXPECT_LT((dyn.T.tail(m.num_dofs - 6) - s.T.head(m.num_dofs - 6)).norm() / scale, 1e-9);
  }
  std::printf("worst relative effort error: %.2e\n", worst);
}

TEST(FullBodyPlant, EffortJacobianMatchesDifferences) {
  const Model& m = testing::DefaultModel();
  const FullBodyPlant plant(m);
  std::mt19937 rng(5);
  const int nz = m.num_dofs, nT = plant.num_efforts();
  for (int k = 0; k < 10; ++k) {
    const State s = Draw(m, plant, rng);
    VectorXd zdd(nz), a(nz), b(nz);
    MatrixXd dT(nz, nT), unused(nz, nz);
    plant.Jacobians(s.z, s.zd, s.T, false, zdd, unused, unused, dT);
    for (int j = 0; j < nT; ++j) {
      VectorXd Ta = s.T, Tb = s.T;
      Ta[j] += 10, Tb[j] -= 10;
      plant.Accelerations(s.z, s.zd, Ta, a);
      plant.Accelerations(s.z, s.zd, Tb, b);
      const VectorXd fd = (a - b) / 20;
      EXPECT_LT((dT.col(j) - fd).norm(), 1e-7 * (1 + fd.norm())) << "effort " << j;
    }
  }
}

// The full F_k: ∂z̈/∂z and ∂z̈/∂ż (automatic differentiation of the inverse dynamics, mapped by
// −M⁻¹Bᵀ) against central differences of the forward dynamics at 100 random states (z̈ is
// quadratic in ż: those differences are exact at any step).
TEST(FullBodyPlant, FullLinearizationMatchesCentralDifferences) {
  const Model& m = testing::DefaultModel();
  const FullBodyPlant plant(m);
  std::mt19937 rng(7);
  const int nz = m.num_dofs, nT = plant.num_efforts();
  double worst_z = 0, worst_zd = 0;
  for (int k = 0; k < 100; ++k) {
    const State s = Draw(m, plant, rng);
    VectorXd zdd(nz), a(nz), b(nz);
    MatrixXd dz(nz, nz), dzd(nz, nz), dT(nz, nT), fz(nz, nz), fzd(nz, nz);
    plant.Jacobians(s.z, s.zd, s.T, true, zdd, dz, dzd, dT);
    for (int j = 0; j < nz; ++j) {
      VectorXd zp = s.z, zm = s.z, vp = s.zd, vm = s.zd;
      const double h = 1e-6;
      zp[j] += h, zm[j] -= h, vp[j] += 1, vm[j] -= 1;
      plant.Accelerations(zp, s.zd, s.T, a);
      plant.Accelerations(zm, s.zd, s.T, b);
      fz.col(j) = (a - b) / (2 * h);
      plant.Accelerations(s.z, vp, s.T, a);
      plant.Accelerations(s.z, vm, s.T, b);
      fzd.col(j) = (a - b) / 2;
    }
    worst_z = std::max(worst_z, (dz - fz).norm() / fz.norm());
    worst_zd = std::max(worst_zd, (dzd - fzd).norm() / fzd.norm());
  }
  std::printf("∂z̈/∂z vs central differences %.1e, ∂z̈/∂ż %.1e (relative, worst of 100)\n", worst_z, worst_zd);
  EXPECT_LT(worst_z, 1e-6);
  EXPECT_LT(worst_zd, 1e-9);
}

}  // namespace
}  // namespace myolive::biomech
