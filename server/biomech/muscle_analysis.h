// The muscle stage of the pipeline (2023 paper, section 2.4): muscle paths and moment arms at
// the current pose, the static optimization of the forces that produce the actuated efforts,
// and the joint-reaction loads at the hips, knees and ankles.
//
// Joint reaction at a joint (child body C, centre c): the net load the parent side transmits to
// C's subtree (inverse dynamics: f_WJ, n_WJ) minus what the muscles crossing the joint carry
// (each muscle's pull on the subtree side, and its moment about c) and minus the reserve
// actuators' moment — the load the joint itself (bones, ligaments) transmits. Expressed, as in
// OpenSim's JointReaction analysis, as the force and moment on the child about the joint centre
// in the child's axes. Reaction joints: the spherical joints that have actuated efforts.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/muscles.h"
#include "server/biomech/static_optimization.h"

namespace myolive::biomech {

struct JointReactionLoad {
  Eigen::Vector3d force_B = Eigen::Vector3d::Zero();   // N, on the child, child axes
  Eigen::Vector3d moment_B = Eigen::Vector3d::Zero();  // N·m, about the joint centre
};

// The reaction joints, by child body: the spherical joints with actuated efforts, in the order
// of model.actuated_efforts.
std::vector<int> ReactionBodies(const Model& model);

class MuscleAnalysis {
 public:
  explicit MuscleAnalysis(const Model& model, const StaticOptimizationOptions& options = {});

  // After SolveInverseDynamics at the poses in kin (and dyn): paths, J, forces, reactions.
  // Does not allocate; never throws (bad input: status kBadInput, forces zero).
  StaticOptimizationStatus Run(const Model& model, const KinematicsWorkspace& kin,
                               const DynamicsWorkspace& dyn);

  const MuscleWorkspace& paths() const { return paths_; }
  const Eigen::VectorXd& forces() const { return forces_; }            // N, per muscle
  const Eigen::VectorXd& activations() const { return activations_; }  // F/F⁰
  const Eigen::VectorXd& reserves() const { return reserves_; }        // N·m, per actuated effort
  const std::vector<int>& reaction_bodies() const { return reaction_bodies_; }
  const std::vector<JointReactionLoad>& reactions() const { return reactions_; }
  int iterations() const { return qp_.iterations(); }
  const StaticOptimizer& optimizer() const { return qp_; }
  // Moment arms of the actuated efforts (n_a × n_F) and those efforts, as last solved.
  const Eigen::MatrixXd& actuated_arms() const { return A_; }
  const Eigen::VectorXd& actuated_efforts() const { return Ta_; }

 private:
  void CalcReactions(const Model& model, const KinematicsWorkspace& kin, const DynamicsWorkspace& dyn);

  MuscleWorkspace paths_;
  StaticOptimizer qp_;
  Eigen::MatrixXd A_;
  Eigen::VectorXd f0_, Ta_, forces_, activations_, reserves_;
  std::vector<int> reaction_bodies_;
  std::vector<JointReactionLoad> reactions_;
  std::vector<std::vector<uint8_t>> in_subtree_;  // [joint body][body]
};

}  // namespace myolive::biomech
