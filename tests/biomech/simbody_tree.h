// The same tree built in Simbody (test-only peer library), for an independent check of the
// inverse dynamics. Compiled without NDEBUG: Debian's Simbody 3.7 crashes in realizeTopology
// when its headers are used with NDEBUG defined.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "server/biomech/inverse_dynamics.h"

namespace myolive::testing {

class SimbodyTree {
 public:
  explicit SimbodyTree(const biomech::Model& model);
  ~SimbodyTree();
  // Sets Simbody's state from our poses/velocities (kin) and accelerations (acc: a_WBo,
  // alpha_WB, zddot), runs Simbody's O(n) inverse dynamics with gravity and the external
  // wrenches as applied body forces, and maps its mobility forces to our T.
  Eigen::VectorXd InverseDynamics(const biomech::KinematicsWorkspace& kin,
                                  const biomech::DynamicsWorkspace& acc, const Eigen::VectorXd& z,
                                  const Eigen::VectorXd& zdot, const Eigen::VectorXd& zddot,
                                  const std::vector<biomech::BodyWrench>& external);
  // Only Simbody's part (state already set by InverseDynamics): for the benchmark.
  void ResidualOnly();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace myolive::testing
