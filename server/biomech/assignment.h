// Minimum-cost assignment (Hungarian method, shortest augmenting paths with potentials) for
// rectangular problems, rows ≤ columns. Sized once; solving allocates nothing.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace myolive::biomech {

class Assignment {
 public:
  Assignment(int max_rows, int max_cols);
  // cost: rows × cols (rows ≤ cols), finite. Writes col_of_row (size rows) and returns the
  // total cost. Every row gets a distinct column.
  double Solve(const Eigen::Ref<const Eigen::MatrixXd>& cost, int* col_of_row);

 private:
  int max_rows_, max_cols_;
  std::vector<double> u_, v_, minv_;
  std::vector<int> p_, way_;
  std::vector<char> used_;
};

}  // namespace myolive::biomech
