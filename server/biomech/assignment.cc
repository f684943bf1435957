#include "server/biomech/assignment.h"

#include <cassert>
#include <limits>

namespace myolive::biomech {

Assignment::Assignment(int max_rows, int max_cols)
    : max_rows_(max_rows), max_cols_(max_cols), u_(max_rows + 1), v_(max_cols + 1),
      minv_(max_cols + 1), p_(max_cols + 1), way_(max_cols + 1), used_(max_cols + 1) {}

double Assignment::Solve(const Eigen::Ref<const Eigen::MatrixXd>& a, int* col_of_row) {
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(a.cols());
  assert(n <= m && n <= max_rows_ && m <= max_cols_);
  (void)max_rows_, (void)max_cols_;
  constexpr double inf = std::numeric_limits<double>::infinity();
  // 1-based arrays; column 0 is the virtual start. p_[j]: row matched to column j.
  std::fill(u_.begin(), u_.begin() + n + 1, 0.0);
  std::fill(v_.begin(), v_.begin() + m + 1, 0.0);
  std::fill(p_.begin(), p_.begin() + m + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p_[0] = i;
    int j0 = 0;
    std::fill(minv_.begin(), minv_.begin() + m + 1, inf);
    std::fill(used_.begin(), used_.begin() + m + 1, 0);
    do {
      used_[j0] = 1;
      const int i0 = p_[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used_[j]) continue;
        const double cur = a(i0 - 1, j - 1) - u_[i0] - v_[j];
        if (cur < minv_[j]) minv_[j] = cur, way_[j] = j0;
        if (minv_[j] < delta) delta = minv_[j], j1 = j;
      }
      for (int j = 0; j <= m; ++j) {
        if (used_[j]) u_[p_[j]] += delta, v_[j] -= delta;
        else minv_[j] -= delta;
      }
      j0 = j1;
    } while (p_[j0] != 0);
    do {
      const int j1 = way_[j0];
      p_[j0] = p_[j1];
      j0 = j1;
    } while (j0);
  }
  double total = 0;
  for (int j = 1; j <= m; ++j)
    if (p_[j] != 0) {
      col_of_row[p_[j] - 1] = j - 1;
      total += a(p_[j] - 1, j - 1);
    }
  return total;
}

}  // namespace myolive::biomech
