#include "server/biomech/muscle_analysis.h"

#include <Eigen/Geometry>
#include <algorithm>

namespace myolive::biomech {

std::vector<int> ReactionBodies(const Model& model) {
  std::vector<int> bodies;
  for (int e : model.actuated_efforts) {
    const int b = model.dof_body[e];
    if (model.bodies[b].joint == JointType::kSpherical &&
        std::find(bodies.begin(), bodies.end(), b) == bodies.end())
      bodies.push_back(b);
  }
  return bodies;
}

MuscleAnalysis::MuscleAnalysis(const Model& model, const StaticOptimizationOptions& options)
    : paths_(model),
      qp_(model.num_muscles(), static_cast<int>(model.actuated_efforts.size()), options),
      A_(Eigen::MatrixXd::Zero(model.actuated_efforts.size(), model.num_muscles())),
      f0_(model.num_muscles()),
      Ta_(Eigen::VectorXd::Zero(model.actuated_efforts.size())),
      forces_(Eigen::VectorXd::Zero(model.num_muscles())),
      activations_(Eigen::VectorXd::Zero(model.num_muscles())),
      reserves_(Eigen::VectorXd::Zero(model.actuated_efforts.size())),
      reaction_bodies_(ReactionBodies(model)),
      in_subtree_(model.num_bodies(), std::vector<uint8_t>(model.num_bodies(), 0)) {
  for (int m = 0; m < model.num_muscles(); ++m) f0_[m] = model.muscles[m].max_force;
  reactions_.resize(reaction_bodies_.size());
  for (int c = 0; c < model.num_bodies(); ++c)
    for (int b = c; b >= 0; b = model.bodies[b].parent) in_subtree_[b][c] = 1;
}

StaticOptimizationStatus MuscleAnalysis::Run(const Model& model, const KinematicsWorkspace& kin,
                                             const DynamicsWorkspace& dyn) {
  if (model.num_muscles() == 0) return StaticOptimizationStatus::kConverged;
  CalcMusclePaths(model, kin, &paths_);
  CalcMomentArms(model, kin, &paths_);
  for (size_t a = 0; a < model.actuated_efforts.size(); ++a) {
    A_.row(a) = paths_.J.col(model.actuated_efforts[a]).transpose();
    Ta_[a] = dyn.T[model.actuated_efforts[a]];
  }
  const StaticOptimizationStatus status = qp_.Solve(A_, f0_, Ta_);
  if (status == StaticOptimizationStatus::kBadInput) {
    forces_.setZero(), activations_.setZero(), reserves_.setZero();
  } else {
    forces_ = qp_.forces();
    activations_ = forces_.cwiseQuotient(f0_);
    reserves_ = qp_.reserves();
  }
  CalcReactions(model, kin, dyn);
  return status;
}

void MuscleAnalysis::CalcReactions(const Model& model, const KinematicsWorkspace& kin,
                                   const DynamicsWorkspace& dyn) {
  for (size_t j = 0; j < reaction_bodies_.size(); ++j) {
    const int C = reaction_bodies_[j];
    Eigen::Vector3d f = dyn.f_WJ[C], n = dyn.n_WJ[C];
    const Eigen::Vector3d& c = kin.p_WB[C];
    ForEachMuscleForce(model, paths_, forces_, [&](int k, const Eigen::Vector3d& pull) {
      if (!in_subtree_[C][model.muscle_points[k].body]) return;
      f -= pull;
      n -= (paths_.p_W.col(k) - c).cross(pull);
    });
    Eigen::Vector3d reserve = Eigen::Vector3d::Zero();  // parent axes (spherical: ẏ = ω_rel)
    for (size_t a = 0; a < model.actuated_efforts.size(); ++a) {
      const int e = model.actuated_efforts[a];
      if (model.dof_body[e] == C) reserve[e - model.bodies[C].first_dof] += reserves_[a];
    }
    n -= kin.R_WB[model.bodies[C].parent] * reserve;
    reactions_[j].force_B = kin.R_WB[C].transpose() * f;
    reactions_[j].moment_B = kin.R_WB[C].transpose() * n;
  }
}

}  // namespace myolive::biomech
