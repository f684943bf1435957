#include "server/biomech/small_dense.h"

#include <cmath>

namespace myolive::biomech {

bool CholeskyInPlace(Eigen::Ref<Eigen::MatrixXd> A) {
  // Column j: L_{j:,j} = (A_{j:,j} − L_{j:,:j} L_{j,:j}ᵀ) / √(·)_jj.
  const Eigen::Index n = A.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    auto c = A.col(j).tail(n - j);
    if (j > 0) c.noalias() -= A.bottomLeftCorner(n - j, j) * A.row(j).head(j).transpose();
    const double d = c[0];
    if (!(d > 0)) return false;
    c /= std::sqrt(d);
  }
  return true;
}

void InvertLower(const Eigen::Ref<const Eigen::MatrixXd>& L, Eigen::Ref<Eigen::MatrixXd> X) {
  // From the last column back: X_jj = 1/L_jj, X_{j+1:,j} = −X_{j+1:,j+1:} L_{j+1:,j} X_jj (the
  // corner's upper part is already zero, so it is multiplied as a dense block).
  const Eigen::Index n = L.rows();
  X.setZero();
  for (Eigen::Index j = n - 1; j >= 0; --j) {
    const double d = 1 / L(j, j);
    X(j, j) = d;
    const Eigen::Index m = n - j - 1;
    if (m == 0) continue;
    auto c = X.col(j).tail(m);
    c.noalias() = X.bottomRightCorner(m, m) * L.col(j).tail(m);
    c *= -d;
  }
}

void SolveLowerTransposedOnTheRight(const Eigen::Ref<const Eigen::MatrixXd>& L, Eigen::Ref<Eigen::MatrixXd> X) {
  // (Y Lᵀ)_{:,j} = Σ_{k≤j} Y_{:,k} L_jk.
  const Eigen::Index n = L.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    auto c = X.col(j);
    if (j > 0) c.noalias() -= X.leftCols(j) * L.row(j).head(j).transpose();
    c /= L(j, j);
  }
}

}  // namespace myolive::biomech
