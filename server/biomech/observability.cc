#include "server/biomech/observability.h"

#include <Eigen/SVD>
#include <cmath>

#include "server/biomech/kinematics.h"

namespace myolive::biomech {

Eigen::VectorXd GenericPose(const Model& model) {
  Eigen::VectorXd z(model.num_dofs);
  for (int j = 0; j < model.num_dofs; ++j) z[j] = 0.3 * std::sin(1.7 * j + 0.5);
  for (const Body& b : model.bodies)
    if (b.joint == JointType::kFree) z.segment<3>(b.first_dof) << 0.1, -0.05, 0.9;
  return z;
}

std::vector<int> FindUnobservedDofs(const Model& model, double tol) {
  std::vector<int> out;
  if (model.num_markers() == 0) {
    for (int j = 0; j < model.num_dofs; ++j) out.push_back(j);
    return out;
  }
  KinematicsWorkspace ws(model);
  CalcObservation(model, GenericPose(model), &ws);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(ws.H, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double cutoff = 1e-9 * std::max(1.0, s.size() ? s[0] : 0.0);
  int rank = 0;
  while (rank < s.size() && s[rank] > cutoff) ++rank;
  const Eigen::MatrixXd N = svd.matrixV().rightCols(model.num_dofs - rank);
  for (int j = 0; j < model.num_dofs; ++j)
    if (N.cols() > 0 && N.row(j).norm() > tol) out.push_back(j);
  return out;
}

}  // namespace myolive::biomech
