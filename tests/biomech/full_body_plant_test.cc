// The full body as an EKF-D plant: its forward dynamics (the paper's explicit M, Q₀, B and a
// Cholesky solve) inverted by the recursive Newton–Euler inverse dynamics at random states, with
// the feet's reactions as states; ∂z̈/∂T against differences (z̈ is affine in T), and the full
// F_k's ∂z̈/∂z, ∂z̈/∂ż against central differences.
#include "server/biomech/full_body_plant.h"

#include <gtest/gtest.h>

#include <random>
#include <Eigen/QR>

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


// The full body with DynamicPlant's default EffortPseudoInverse (a QR of Dᵀ) instead of its own.
class DefaultPseudoInversePlant : public DynamicPlant {
 public:
  explicit DefaultPseudoInversePlant(const FullBodyPlant& p) : p_(p) {}
  int num_coordinates() const override { return p_.num_coordinates(); }
  int num_efforts() const override { return p_.num_efforts(); }
  int num_measured_efforts() const override { return p_.num_measured_efforts(); }
  int num_marker_coordinates() const override { return p_.num_marker_coordinates(); }
  void Accelerations(In z, In zd, In T, Eigen::Ref<VectorXd> zdd) const override { p_.Accelerations(z, zd, T, zdd); }
  void Jacobians(In z, In zd, In T, bool full, Eigen::Ref<VectorXd> zdd, Eigen::Ref<MatrixXd> dz,
                 Eigen::Ref<MatrixXd> dzd, Eigen::Ref<MatrixXd> dT) const override {
    p_.Jacobians(z, zd, T, full, zdd, dz, dzd, dT);
  }
  void Markers(In z, Eigen::Ref<VectorXd> m, Eigen::Ref<MatrixXd> J) const override { p_.Markers(z, m, J); }

 private:
  const FullBodyPlant& p_;
};

// D⁺ and the null-space basis Z of D = ∂z̈/∂T, the plant's (from C Cᵀ) and the default (a QR
// of Dᵀ), against the definitions: D D⁺ = I, D⁺D symmetric, D Z = 0, Zᵀ Z = I and
// D⁺D + Z Zᵀ = I (together: Z spans the whole null space).
TEST(FullBodyPlant, EffortPseudoInverseAndNullSpace) {
  const Model& m = testing::DefaultModel();
  const FullBodyPlant plant(m);
  const DefaultPseudoInversePlant qr(plant);
  std::mt19937 rng(5);
  const int nz = m.num_dofs, nT = plant.num_efforts();
  double worst = 0;
  for (int k = 0; k < 5; ++k) {
    const State s = Draw(m, plant, rng);
    VectorXd zdd(nz);
    MatrixXd dz(nz, nz), dzd(nz, nz), D(nz, nT);
    plant.Jacobians(s.z, s.zd, s.T, false, zdd, dz, dzd, D);
    for (const DynamicPlant* p : {static_cast<const DynamicPlant*>(&plant), static_cast<const DynamicPlant*>(&qr)}) {
      MatrixXd Dp(nT, nz), Z(nT, nT - nz);
      p->EffortPseudoInverse(D, Dp, Z);
      const MatrixXd DpD = Dp * D;
      const double e[] = {(D * Dp - MatrixXd::Identity(nz, nz)).norm(), (DpD - DpD.transpose()).norm(),
                          (D * Z).norm() / D.norm(), (Z.transpose() * Z - MatrixXd::Identity(nT - nz, nT - nz)).norm(),
                          (DpD + Z * Z.transpose() - MatrixXd::Identity(nT, nT)).norm()};
      for (double x : e) worst = std::max(worst, x);
    }
  }
  std::printf("D⁺ and null space: worst deviation from the definitions %.1e\n", worst);
  EXPECT_LT(worst, 1e-8);  // D's condition number: M⁻¹ from toes to trunk
}

// The filter propagates P through F's blocks (PropagateCovariance) and builds Q_k from them,
// the shaped effort noise through D D⁺ = I: one prediction of the full body against the dense
// Φ P Φᵀ + Q_k, Φ = I + FΔt (+ F²Δt²/2), Q_k by Eq. 19 with S_T = S_a D⁺D⁺ᵀ + N diag(S) N from
// a complete orthogonal decomposition's pseudo-inverse, for each F, Φ and effort noise (the
// shaped one with the plant's D⁺ and the default's).
TEST(FullBodyPlant, BlockPredictionMatchesTheDenseFormulas) {
  const Model& m = testing::DefaultModel();
  const FullBodyPlant full_body(m, FullBodyPriors::Recommended());
  const DefaultPseudoInversePlant qr(full_body);
  std::mt19937 rng(11);
  const int nz = m.num_dofs, nT = full_body.num_efforts(), n = 2 * nz + nT;
  const State s = Draw(m, full_body, rng);
  for (auto lin : {EkfDLinearization::kFull, EkfDLinearization::kSimplified})
    for (auto tr : {EkfDTransition::kFirstOrder, EkfDTransition::kSecondOrder})
      for (auto noise : {EkfDEffortNoise::kAccelerations, EkfDEffortNoise::kPerEffort})
        for (const DynamicPlant* plant : {static_cast<const DynamicPlant*>(&full_body), static_cast<const DynamicPlant*>(&qr)}) {
        if (plant == &qr && noise == EkfDEffortNoise::kPerEffort) continue;
        EkfDOptions o = FullBodyEkfDOptions(m, 100);
        o.linearization = lin, o.transition = tr, o.effort_noise = noise;
        EkfD f(*plant, o);
        f.Initialize(s.z, s.zd, s.T, VectorXd::LinSpaced(n, 1e-4, 1e-2));
        f.Predict();  // a dense P for the second prediction
        const MatrixXd P0 = f.P();
        f.Predict();
        const MatrixXd F = f.F();
        const double dt = o.dt;
        MatrixXd Phi = MatrixXd::Identity(n, n) + F * dt;
        if (tr == EkfDTransition::kSecondOrder) Phi += 0.5 * dt * dt * F * F;
        const VectorXd S = o.sigma_t.array().square() / dt;
        MatrixXd Qp = MatrixXd::Zero(n, n);
        if (noise == EkfDEffortNoise::kAccelerations) {
          const MatrixXd D = F.block(nz, 2 * nz, nz, nT);
          const MatrixXd Dp = D.completeOrthogonalDecomposition().pseudoInverse();
          const MatrixXd N = MatrixXd::Identity(nT, nT) - Dp * D;
          Qp.bottomRightCorner(nT, nT) = o.sigma_a * o.sigma_a / dt * Dp * Dp.transpose() + N * S.asDiagonal() * N;
        } else {
          Qp.bottomRightCorner(nT, nT) = S.asDiagonal();
        }
        const MatrixXd FQ = F * Qp;
        const MatrixXd Qk = Qp * dt + (FQ + FQ.transpose()) * (dt * dt / 2) + FQ * F.transpose() * (dt * dt * dt / 3);
        const MatrixXd expected = Phi * P0 * Phi.transpose() + Qk;
        const double e = (f.P() - expected).norm() / expected.norm();
        const double eq = (f.Qk() - Qk).norm() / Qk.norm();
        std::printf("%s F, Φ order %d, %s noise%s: P %.1e, Q_k %.1e (relative)\n", ToString(lin).c_str(),
                    tr == EkfDTransition::kFirstOrder ? 1 : 2,
                    noise == EkfDEffortNoise::kAccelerations ? "shaped" : "per-effort",
                    plant == &qr ? " (default D⁺)" : "", e, eq);
        EXPECT_LT(e, 1e-9);
        EXPECT_LT(eq, 1e-9);
      }
}

}  // namespace
}  // namespace myolive::biomech
