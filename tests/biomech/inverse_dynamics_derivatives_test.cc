#include "server/biomech/inverse_dynamics_derivatives.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/biomech/dynamics_states.h"

namespace myolive::biomech {
namespace {

using namespace dynamics_testing;  // random subjects and states

// The derivatives of T(z, ż, z̈) with the feet's wrenches held fixed about their origins
// (automatic differentiation) against central differences of SolveInverseDynamics, at 200
// random states; and T itself equal to it.
TEST(InverseDynamicsDerivatives, InverseDynamicsDerivativesMatchFiniteDifferences) {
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
      const Eigen::Vector3d rG = kin.R_WB[b] * m.bodies[b].p_BG;
      fixed[b].f_W = s.ext[b].f_W;
      fixed[b].n_WO = s.ext[b].n_WG + rG.cross(s.ext[b].f_W);
    }
    auto T_at = [&](const Eigen::VectorXd& z, const Eigen::VectorXd& zd) {
      RandomState t = s;
      t.z = z, t.zd = zd;
      CalcBodyPoses(m, z, &kin);
      for (int b = 0; b < m.num_bodies(); ++b)
        t.ext[b].n_WG = fixed[b].n_WO - (kin.R_WB[b] * m.bodies[b].p_BG).cross(fixed[b].f_W);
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

}  // namespace
}  // namespace myolive::biomech
