// Dense kernels at the filters' sizes (n ≈ 50–70), where Eigen 3.4's blocked LLT and triangular
// solves lose to one matrix–vector product per column (measured at n = 52 / 64: Cholesky 3.3 /
// 5.8 µs against 5.5 / 8.0, L⁻¹ 4.0 / 7.2 against 10 / 16, X L⁻ᵀ 4.7 / 6.2 against 6.8 / 10.5).
// Allocate nothing; only the lower triangle of a factor is read. Used by the EKF-K and the EKF-D.
#pragma once

#include <Eigen/Core>

namespace myolive::biomech {

// A = L Lᵀ: L into A's lower triangle (left-looking), the strictly upper part untouched and
// never read. False if A is not positive definite (A then partly overwritten).
bool CholeskyInPlace(Eigen::Ref<Eigen::MatrixXd> A);

// X = L⁻¹ for L lower triangular (X's strictly upper part zeroed). X must not alias L.
void InvertLower(const Eigen::Ref<const Eigen::MatrixXd>& L, Eigen::Ref<Eigen::MatrixXd> X);

// X ← X L⁻ᵀ for L lower triangular (the solve of Y Lᵀ = X, column by column).
void SolveLowerTransposedOnTheRight(const Eigen::Ref<const Eigen::MatrixXd>& L, Eigen::Ref<Eigen::MatrixXd> X);

}  // namespace myolive::biomech
