// Static optimization: KKT conditions on 1000 seeded random instances, agreement with an
// independent solver (a semismooth Newton method on the dual, written here), warm starts,
// reserves and bad input.
#include "server/biomech/static_optimization.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "tests/alloc_counter.h"
#include "tests/biomech/qp_reference.h"

namespace myolive::biomech {
namespace {

using testing::DualNewton;
using testing::ExpectKkt;

struct Instance {
  Eigen::MatrixXd A;  // n_a × n_F, m
  Eigen::VectorXd f0, T;
};

// Moment-arm-like matrices: each muscle crosses 1–3 of the n_a components with arms up to 6 cm;
// T from forces inside the box (feasible without reserves) unless `overload`.
Instance RandomInstance(std::mt19937& rng, int nF = 86, int na = 14, double overload = 1.0) {
  std::uniform_real_distribution<double> arm(-0.06, 0.06), f0(100, 3500), u(0, 1);
  std::uniform_int_distribution<int> comp(0, na - 1), ncross(1, 3);
  Instance I{Eigen::MatrixXd::Zero(na, nF), Eigen::VectorXd(nF), Eigen::VectorXd(na)};
  Eigen::VectorXd F(nF);
  for (int i = 0; i < nF; ++i) {
    for (int c = ncross(rng); c > 0; --c) I.A(comp(rng), i) = arm(rng);
    I.f0[i] = f0(rng);
    F[i] = u(rng) < 0.4 ? 0.0 : u(rng) * u(rng) * I.f0[i];
  }
  I.T = overload * (I.A * F);
  return I;
}

TEST(StaticOptimization, SatisfiesKktAndMatchesAnIndependentDualSolverOn1000Instances) {
  std::mt19937 rng(1987);
  StaticOptimizer s(86, 14);
  int max_it = 0, total_it = 0;
  double worst = 0;
  for (int t = 0; t < 1000; ++t) {
    const Instance I = RandomInstance(rng);
    const auto status = s.Solve(I.A, I.f0, I.T, /*warm=*/false);
    ASSERT_TRUE(status == StaticOptimizationStatus::kConverged ||
                status == StaticOptimizationStatus::kReservesNeeded) << ToString(status);
    ExpectKkt(s, I.T);
    const Eigen::VectorXd x = DualNewton(s.scaled_A(), I.T, 86);
    worst = std::max(worst, (x - s.x()).lpNorm<Eigen::Infinity>());
    EXPECT_LT((x - s.x()).lpNorm<Eigen::Infinity>(), 1e-6);
    max_it = std::max(max_it, s.iterations());
    total_it += s.iterations();
  }
  std::cout << "cold starts: mean " << total_it / 1000.0 << " iterations, max " << max_it
            << "; largest difference to the dual solver " << worst << " (scaled)\n";
}

TEST(StaticOptimization, WarmStartsOnASlowlyChangingSequenceConvergeToTheSameSolutionFaster) {
  std::mt19937 rng(7);
  Instance I = RandomInstance(rng);
  StaticOptimizer warm(86, 14), cold(86, 14);
  int warm_it = 0, cold_it = 0;
  Eigen::VectorXd T0 = I.T;
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd T = T0 * (1 + 0.3 * std::sin(0.05 * k));  // 100 Hz, a slow cycle
    ASSERT_NE(warm.Solve(I.A, I.f0, T, true), StaticOptimizationStatus::kIterationLimit);
    ASSERT_NE(cold.Solve(I.A, I.f0, T, false), StaticOptimizationStatus::kIterationLimit);
    ExpectKkt(warm, T);
    EXPECT_LT((warm.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-7);
    warm_it += warm.iterations(), cold_it += cold.iterations();
  }
  std::cout << "iterations per frame: warm " << warm_it / 200.0 << ", cold " << cold_it / 200.0 << "\n";
  EXPECT_LT(warm_it, cold_it);
}

TEST(StaticOptimization, ReservesCarryWhatTheMusclesCannot) {
  std::mt19937 rng(3);
  const Instance I = RandomInstance(rng, 86, 14, /*overload=*/30.0);
  StaticOptimizer s(86, 14);
  EXPECT_EQ(s.Solve(I.A, I.f0, I.T, false), StaticOptimizationStatus::kReservesNeeded);
  ExpectKkt(s, I.T);
  EXPECT_GT(s.reserves().lpNorm<Eigen::Infinity>(), 1.0);
  EXPECT_TRUE((s.forces().array() <= I.f0.array() + 1e-9).all());
  EXPECT_TRUE((s.forces().array() >= -1e-9).all());
  // The efforts are met exactly by muscles plus reserves.
  EXPECT_LT((I.A * s.forces() + s.reserves() - I.T).norm(), 1e-8 * I.T.norm());
}

TEST(StaticOptimization, BadInputIsReportedAndDoesNotSpoilTheNextFrame) {
  std::mt19937 rng(4);
  const Instance I = RandomInstance(rng);
  StaticOptimizer s(86, 14);
  ASSERT_EQ(s.Solve(I.A, I.f0, I.T), StaticOptimizationStatus::kConverged);
  Eigen::VectorXd bad = I.T;
  bad[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(s.Solve(I.A, I.f0, bad), StaticOptimizationStatus::kBadInput);
  Eigen::VectorXd f0 = I.f0;
  f0[0] = 0;
  EXPECT_EQ(s.Solve(I.A, f0, I.T), StaticOptimizationStatus::kBadInput);
  EXPECT_EQ(s.Solve(I.A.leftCols(10), I.f0.head(10), I.T), StaticOptimizationStatus::kBadInput);
  EXPECT_EQ(s.Solve(I.A, I.f0, I.T), StaticOptimizationStatus::kConverged);
  ExpectKkt(s, I.T);
}

TEST(StaticOptimization, SolveDoesNotAllocate) {
  std::mt19937 rng(5);
  const Instance I = RandomInstance(rng);
  StaticOptimizer s(86, 14);
  s.Solve(I.A, I.f0, I.T);
  const Eigen::VectorXd T = 1.01 * I.T;
  testing::CountAllocations count;
  s.Solve(I.A, I.f0, T);
  EXPECT_EQ(count.count(), 0u);
}

}  // namespace
}  // namespace myolive::biomech
