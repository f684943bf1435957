// The small dense kernels against Eigen's LLT and triangular solves, at the filters' sizes.
#include "server/biomech/small_dense.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

namespace myolive::biomech {
namespace {

using Eigen::MatrixXd;

MatrixXd RandomSpd(int n, unsigned seed) {
  std::srand(seed);
  const MatrixXd R = MatrixXd::Random(n, n + 3);
  return R * R.transpose() + 0.1 * MatrixXd::Identity(n, n);
}

TEST(SmallDense, CholeskyInverseAndSolveMatchEigen) {
  for (int n : {1, 7, 52, 64}) {
    const MatrixXd A = RandomSpd(n, n);
    const Eigen::LLT<MatrixXd> llt(A);
    MatrixXd L = MatrixXd::Constant(n, n, 7.0);  // the upper part must stay untouched
    L.triangularView<Eigen::Lower>() = A;
    ASSERT_TRUE(CholeskyInPlace(L));
    EXPECT_EQ(L.triangularView<Eigen::StrictlyUpper>().toDenseMatrix(),
              MatrixXd::Constant(n, n, 7.0).triangularView<Eigen::StrictlyUpper>().toDenseMatrix());
    const MatrixXd Lf = L.triangularView<Eigen::Lower>();
    const MatrixXd Le = llt.matrixL();
    EXPECT_LT((Lf - Le).norm() / Le.norm(), 1e-13) << n;

    MatrixXd X(n, n);
    InvertLower(L, X);
    MatrixXd Xe = MatrixXd::Identity(n, n);
    llt.matrixL().solveInPlace(Xe);
    EXPECT_LT((X - Xe).norm() / Xe.norm(), 1e-12) << n;

    const MatrixXd B = MatrixXd::Random(n + 5, n);
    MatrixXd Y = B;
    SolveLowerTransposedOnTheRight(L, Y);
    EXPECT_LT((Y * Lf.transpose() - B).norm() / B.norm(), 1e-12) << n;
  }
}

TEST(SmallDense, CholeskyRefusesAMatrixThatIsNotPositiveDefinite) {
  MatrixXd A = RandomSpd(20, 3);
  A(12, 12) = -1;
  EXPECT_FALSE(CholeskyInPlace(A));
  MatrixXd Z = MatrixXd::Zero(4, 4);
  EXPECT_FALSE(CholeskyInPlace(Z));
}

}  // namespace
}  // namespace myolive::biomech
