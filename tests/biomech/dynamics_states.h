// Random scaled subjects and states for the dynamics tests (inverse dynamics, equations of
// motion, their derivatives).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <random>
#include <vector>

#include "server/biomech/body_parameters.h"
#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/kinematics.h"
#include "tests/biomech/test_util.h"

namespace myolive::biomech::dynamics_testing {

// A scaled subject: random k in [0.85, 1.15], 72 kg.
inline Model Subject(std::mt19937& rng) {
  Model m = testing::DefaultModel();
  std::uniform_real_distribution<double> kd(0.85, 1.15);
  Eigen::VectorXd k(m.num_scale_factors);
  for (int i = 0; i < k.size(); ++i) k[i] = kd(rng);
  ApplyScaleFactors(k, &m);
  ScaleBodySegmentParameters(72.0, &m);
  return m;
}

struct RandomState {
  Eigen::VectorXd z, zd, zdd;
  std::vector<BodyWrench> ext;
};

inline RandomState Draw(const Model& m, std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  RandomState s;
  s.z = testing::RandomPose(m, rng);
  s.zd = Eigen::VectorXd::NullaryExpr(m.num_dofs, [&] { return 3.0 * n(rng); });
  s.zdd = Eigen::VectorXd::NullaryExpr(m.num_dofs, [&] { return 30.0 * n(rng); });
  s.ext.resize(m.num_bodies());
  for (const char* foot : {"foot_r", "foot_l"}) {
    BodyWrench& w = s.ext[m.FindBody(foot).value];
    w.f_W = Eigen::Vector3d(100 * n(rng), 100 * n(rng), 400 + 200 * n(rng));
    w.n_WG = Eigen::Vector3d(20 * n(rng), 20 * n(rng), 5 * n(rng));
  }
  return s;
}

inline Eigen::VectorXd Recursive(const Model& m, const RandomState& s, KinematicsWorkspace* kin,
                          DynamicsWorkspace* dyn) {
  CalcBodyPoses(m, s.z, kin);
  CalcBodyVelocities(m, s.zd, kin);
  dyn->external = s.ext;
  SolveInverseDynamics(m, *kin, s.zd, s.zdd, dyn);
  return dyn->T;
}

inline double Rel(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

}  // namespace myolive::biomech::dynamics_testing
