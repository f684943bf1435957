// Exact derivatives of the inverse dynamics (inverse_dynamics.h) with respect to z and ż, for the
// EKF-D's full linearization (2025 paper, Eq. 15).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "server/biomech/model.h"

namespace myolive::biomech {

// An external wrench held fixed in the world while the pose changes: a force and its moment
// about the body's origin, world axes (the EKF-D's feet: the ground's wrench about the ankle).
struct OriginWrench {
  Eigen::Vector3d f_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_WO = Eigen::Vector3d::Zero();
};

// The inverse dynamics' efforts T(z, ż, z̈) (SolveInverseDynamics, with `external` per body,
// empty: none) and their exact derivatives ∂T/∂z and ∂T/∂ż at fixed z̈ and external wrenches,
// by forward-mode automatic differentiation of the same recursion (8 tangent directions per
// pass). T is quadratic in ż, so ∂T/∂ż could also be had from central differences
// exactly; ∂T/∂z could not. Allocates its workspace; InverseDynamicsDerivatives keeps one.
void CalcInverseDynamicsDerivatives(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& z,
                                    const Eigen::Ref<const Eigen::VectorXd>& zdot,
                                    const Eigen::Ref<const Eigen::VectorXd>& zddot,
                                    const std::vector<OriginWrench>& external, Eigen::VectorXd* T,
                                    Eigen::MatrixXd* dT_dz, Eigen::MatrixXd* dT_dzdot);

// CalcInverseDynamicsDerivatives with its workspace (the dual numbers): Calc allocates nothing
// once the outputs have their sizes (the EKF-D's linearization, every frame). Not thread-safe.
class InverseDynamicsDerivatives {
 public:
  explicit InverseDynamicsDerivatives(const Model& model);  // holds a reference
  ~InverseDynamicsDerivatives();
  void Calc(const Eigen::Ref<const Eigen::VectorXd>& z, const Eigen::Ref<const Eigen::VectorXd>& zdot,
            const Eigen::Ref<const Eigen::VectorXd>& zddot, const std::vector<OriginWrench>& external,
            Eigen::VectorXd* T, Eigen::MatrixXd* dT_dz, Eigen::MatrixXd* dT_dzdot);

 private:
  struct Impl;
  const Model& model_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace myolive::biomech
