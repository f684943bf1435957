#include "server/biomech/body_parameters.h"

#include <Eigen/Eigenvalues>

namespace myolive::biomech {

double TotalMass(const Model& model) {
  double m = 0;
  for (const Body& b : model.bodies) m += b.mass;
  return m;
}

namespace {
// S = ½ tr(I) 1 − I, with negative principal values (an inertia that breaks the triangle
// inequality, as rounded published tables can) set to zero.
Eigen::Matrix3d PhysicalSecondMoments(const Eigen::Matrix3d& I) {
  const Eigen::Matrix3d S = 0.5 * I.trace() * Eigen::Matrix3d::Identity() - I;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S);
  if (eig.eigenvalues().minCoeff() >= 0) return S;
  return eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() *
         eig.eigenvectors().transpose();
}
}  // namespace

void ScaleBodySegmentParameters(double subject_mass, Model* model) {
  double total = 0;
  for (Body& b : model->bodies) {
    const Eigen::Vector3d k = BodyScale(b, model->k);
    b.mass = b.mass_ref * k.prod();
    total += b.mass;
  }
  const double normalise = subject_mass > 0 ? subject_mass / total : 1.0;
  for (Body& b : model->bodies) {
    const Eigen::Vector3d k = BodyScale(b, model->k);
    b.mass *= normalise;
    b.p_BG = k.cwiseProduct(b.p_BG_ref);
    const Eigen::Matrix3d S_ref = PhysicalSecondMoments(b.I_BG_ref);
    const Eigen::Matrix3d S = (b.mass / b.mass_ref) * k.asDiagonal() * S_ref * k.asDiagonal();
    b.I_BG = S.trace() * Eigen::Matrix3d::Identity() - S;
  }
}

}  // namespace myolive::biomech
