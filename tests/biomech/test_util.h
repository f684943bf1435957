// Shared helpers for the biomech tests.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <random>

#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"
#include "server/models/model_loader.h"

namespace myolive::testing {

inline const biomech::Model& DefaultModel() {
  static const biomech::Model m = models::BuildModel(models::DefaultModelSpec());
  return m;
}

// Random pose: pelvis near 1 m height, α and γ in [-π, π], β in [-β_max, β_max].
inline Eigen::VectorXd RandomPose(const biomech::Model& model, std::mt19937& rng,
                                  double beta_max = 1.4) {
  std::uniform_real_distribution<double> pi(-M_PI, M_PI), beta(-beta_max, beta_max),
      u(-0.5, 0.5);
  Eigen::VectorXd z(model.num_dofs);
  for (const auto& b : model.bodies) {
    double* q = z.data() + b.first_dof;
    switch (b.joint) {
      case biomech::JointType::kFree:
        q[0] = u(rng); q[1] = u(rng); q[2] = 1.0 + u(rng);
        q[3] = pi(rng); q[4] = beta(rng); q[5] = pi(rng);
        break;
      case biomech::JointType::kSpherical:
        q[0] = pi(rng); q[1] = beta(rng); q[2] = pi(rng);
        break;
      default:
        for (int i = 0; i < b.num_dofs; ++i) q[i] = pi(rng);
    }
  }
  return z;
}

// Kinetic plus potential energy from the poses and velocities in kin (the power-balance tests).
inline double MechanicalEnergy(const biomech::Model& m, const biomech::KinematicsWorkspace& k) {
  double E = 0;
  for (int b = 0; b < m.num_bodies(); ++b) {
    const biomech::Body& B = m.bodies[b];
    const Eigen::Vector3d rG = k.R_WB[b] * B.p_BG;
    const Eigen::Vector3d vG = k.v_WBo[b] + k.w_WB[b].cross(rG);
    const Eigen::Matrix3d I = k.R_WB[b] * B.I_BG * k.R_WB[b].transpose();
    E += 0.5 * B.mass * vG.squaredNorm() + 0.5 * k.w_WB[b].dot(I * k.w_WB[b]) -
         B.mass * m.gravity.dot(k.p_WB[b] + rG);
  }
  return E;
}

}  // namespace myolive::testing
