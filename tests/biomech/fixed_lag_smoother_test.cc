// The fixed-lag smoother against an independent formulation: on a linear system with Gaussian
// noise, the Kalman filter of the state augmented by its last `lag` copies estimates x_{k−lag}
// given the data to k — exactly the fixed-lag smoothed state. Both run on the same
// measurements; the smoother is fed the plain filter's predictions and corrections.
#include "server/biomech/fixed_lag_smoother.h"

#include "tests/alloc_counter.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <Eigen/LU>
#include <random>

namespace myolive::biomech {
namespace {

TEST(FixedLagSmoother, EqualsTheAugmentedStateKalmanFilterOnALinearSystem) {
  const int n = 3, lag = 3;
  const double dt = 0.01;
  EkfDOptions o;
  o.dt = dt;
  o.transition = EkfDTransition::kSecondOrder;
  // ẋ = F x (a damped oscillator and a drifting bias): Φ = I + FΔt + (FΔt)²/2 exactly as the
  // smoother forms it.
  Eigen::MatrixXd F(n, n);
  F << 0, 1, 0, -40, -0.5, 1, 0, 0, 0;
  const Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(n, n) + F * dt + 0.5 * (F * dt) * (F * dt);
  const Eigen::MatrixXd Q = Eigen::Vector3d(1e-6, 1e-4, 1e-2).asDiagonal();
  Eigen::MatrixXd H(1, n);
  H << 1, 0, 0;
  const double R = 1e-4;
  // Augmented: [x_k; x_{k−1}; …; x_{k−lag}].
  const int na = n * (lag + 1);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(na, na), Qa = Eigen::MatrixXd::Zero(na, na), Ha = Eigen::MatrixXd::Zero(1, na);
  A.topLeftCorner(n, n) = Phi;
  A.bottomLeftCorner(n * lag, n * lag).setIdentity();
  Qa.topLeftCorner(n, n) = Q;
  Ha.leftCols(n) = H;
  Eigen::VectorXd x = Eigen::Vector3d(0.1, 0, 0.5), xa = Eigen::VectorXd::Zero(na);
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, n), Pa = Eigen::MatrixXd::Zero(na, na);
  for (int i = 0; i <= lag; ++i)
    for (int j = 0; j <= lag; ++j) Pa.block(n * i, n * j, n, n) = P;  // the copies start equal
  for (int i = 0; i <= lag; ++i) xa.segment(n * i, n) = x;
  FixedLagSmoother smoother(n, lag, o);
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  Eigen::VectorXd truth = Eigen::Vector3d(0.2, 0, 0.3);
  auto correct = [&](Eigen::VectorXd* xv, Eigen::MatrixXd* Pm, const Eigen::MatrixXd& Hm, double y) {
    const Eigen::MatrixXd S = Hm * *Pm * Hm.transpose() + Eigen::MatrixXd::Constant(1, 1, R);
    const Eigen::MatrixXd K = *Pm * Hm.transpose() * S.inverse();
    *xv += K * (y - (Hm * *xv)(0));
    *Pm = (*Pm - K * Hm * *Pm).eval();
    *Pm = (0.5 * (*Pm + Pm->transpose())).eval();
  };
  double y = (H * truth)(0) + std::sqrt(R) * normal(rng);
  correct(&x, &P, H, y);
  correct(&xa, &Pa, Ha, y);
  ASSERT_TRUE(smoother.Corrected(x, P));
  double worst = 0;
  int compared = 0;
  for (int k = 1; k < 300; ++k) {
    truth = Phi * truth + Eigen::Vector3d(1e-3 * normal(rng), 1e-2 * normal(rng), 0.1 * normal(rng));
    y = (H * truth)(0) + std::sqrt(R) * normal(rng);
    x = Phi * x, P = Phi * P * Phi.transpose() + Q;
    smoother.Predicted(x, P, F);
    xa = A * xa, Pa = A * Pa * A.transpose() + Qa;
    correct(&x, &P, H, y);
    correct(&xa, &Pa, Ha, y);
    ASSERT_TRUE(smoother.Corrected(x, P));
    EXPECT_EQ(smoother.ready(), k >= lag);
    if (!smoother.ready()) continue;
    const Eigen::VectorXd lagged = xa.tail(n);
    worst = std::max(worst, (smoother.smoothed() - lagged).norm() / lagged.norm());
    ++compared;
  }
  std::printf("%d frames: smoothed state against the augmented filter's, worst %.2e relative\n", compared, worst);
  EXPECT_LT(worst, 1e-9);
  {  // a frame allocates nothing
    testing::CountAllocations count;
    smoother.Predicted(x, P, F);
    smoother.Corrected(x, P);
    EXPECT_EQ(count.count(), 0u);
  }
  // A frame without a prediction into it begins a new stretch.
  ASSERT_TRUE(smoother.Corrected(x, P));
  EXPECT_FALSE(smoother.ready());
  EXPECT_THROW(FixedLagSmoother(n, 0, o), std::invalid_argument);
}

}  // namespace
}  // namespace myolive::biomech
