#include "server/biomech/scaling.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace myolive::biomech {

const char* ToString(ScalingStatus s) {
  switch (s) {
    case ScalingStatus::kConverged: return "converged";
    case ScalingStatus::kIterationLimit: return "iteration limit";
    case ScalingStatus::kResidualTooLarge: return "residual too large";
    case ScalingStatus::kImplausibleScale: return "implausible scale factors";
    case ScalingStatus::kTooFewMarkers: return "too few markers";
  }
  return "?";
}

ScalingResult SolveScaling(const Model& model_in, const Eigen::Ref<const Eigen::VectorXd>& y_in,
                           const Eigen::Ref<const Eigen::VectorXd>& z0,
                           const Eigen::Ref<const Eigen::VectorXd>& k0,
                           const ScalingOptions& o) {
  // Joint-centre targets enter as markers at the bodies' origins, after the real ones.
  const int n_real = model_in.num_markers();
  Model augmented;
  Eigen::VectorXd y_aug;
  if (!o.joint_centres.empty()) {
    augmented = model_in;
    y_aug.resize(3 * (n_real + o.joint_centres.size()));
    y_aug.head(3 * n_real) = y_in;
    for (size_t t = 0; t < o.joint_centres.size(); ++t) {
      Marker centre;
      centre.name = augmented.bodies[o.joint_centres[t].body].name + " joint centre";
      centre.body = o.joint_centres[t].body;
      augmented.markers.push_back(centre);
      y_aug.segment<3>(3 * (n_real + t)) = o.joint_centres[t].p_W;
    }
  }
  const Model& reference = o.joint_centres.empty() ? model_in : augmented;
  const Eigen::Ref<const Eigen::VectorXd> y = o.joint_centres.empty() ? y_in : Eigen::Ref<const Eigen::VectorXd>(y_aug);
  const int nz = reference.num_dofs, nk = o.solve_scale ? reference.num_scale_factors : 0;
  const int nm = reference.num_markers(), n = nz + nk;
  ScalingResult r;
  r.z = z0, r.k = k0;
  std::vector<int> vis;
  for (int i = 0; i < nm; ++i)
    if (y.segment<3>(3 * i).allFinite()) vis.push_back(i);
  if (static_cast<int>(vis.size()) < 4) return r;
  Model model = reference;
  if (o.solve_scale) ApplyScaleFactors(k0, &model);  // positions only: keep adjusted markers
  KinematicsWorkspace kin(model);
  Eigen::MatrixXd dm_dk(3 * nm, reference.num_scale_factors);
  std::vector<bool> rot(nz, true);
  for (const Body& b : model.bodies)
    if (b.joint == JointType::kFree)
      for (int i = 0; i < 3; ++i) rot[b.first_dof + i] = false;
  const double wk = 1.0 / (o.k_prior_sigma * o.k_prior_sigma);
  const double wz = 1.0 / (o.z_prior_sigma * o.z_prior_sigma);
  // Spherical joints whose parent's orientation is absolute too: near the reference pose the
  // relative rotation's angles are the differences of the absolute ones.
  struct JointPrior { int child, parent; double w; };  // dofs, child > parent
  std::vector<JointPrior> joint_priors;
  std::vector<bool> leg(model.num_bodies(), false);  // the feet and their ancestors below the root
  for (int f : model.feet)
    for (int b = f; b >= 0 && model.bodies[b].parent >= 0; b = model.bodies[b].parent) leg[b] = true;
  for (const Body& b : model.bodies)
    if (leg[&b - model.bodies.data()] && b.joint == JointType::kSpherical && b.parent >= 0 &&
        HasAbsoluteOrientation(model.bodies[b.parent].joint)) {
      const Body& p = model.bodies[b.parent];
      const int pd = p.first_dof + (p.joint == JointType::kFree ? 3 : 0);
      for (int i = 0; i < 3; ++i)
        if (o.joint_prior_sigma[i] > 0)
          joint_priors.push_back({b.first_dof + i, pd + i, 1 / (o.joint_prior_sigma[i] * o.joint_prior_sigma[i])});
    }
  // Cost and normal equations at (z, k); the priors are scaled to metres² by 1e-4 so that they
  // stay weak against centimetre residuals.
  Eigen::MatrixXd J(3 * vis.size(), n);
  Eigen::VectorXd res(3 * vis.size());
  auto evaluate = [&](const Eigen::VectorXd& z, const Eigen::VectorXd& k, Eigen::MatrixXd* JtJ,
                      Eigen::VectorXd* Jtr) {
    if (o.solve_scale) ApplyScaleFactors(k, &model);
    CalcObservation(model, z, &kin);
    double cost = 0;
    if (JtJ && o.solve_scale) CalcMarkerScaleJacobian(reference, kin, dm_dk);
    // Stack the visible markers' rows: JᵀJ as one symmetric rank update (lower triangle).
    for (size_t v = 0; v < vis.size(); ++v) {
      const int i = vis[v];
      const double w = i < n_real ? 1.0 : o.joint_centre_weight;  // rows scaled by √weight
      const Eigen::Vector3d e = w * (y.segment<3>(3 * i) - kin.m.segment<3>(3 * i));
      cost += e.squaredNorm();
      if (!JtJ) continue;
      J.block(3 * v, 0, 3, nz) = w * kin.H.middleRows(3 * i, 3);
      if (nk) J.block(3 * v, nz, 3, nk) = w * dm_dk.middleRows(3 * i, 3);
      res.segment<3>(3 * v) = e;
    }
    if (JtJ) {
      JtJ->setZero(n, n);
      JtJ->selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
      *Jtr = J.transpose() * res;
    }
    const double prior = 1e-4;
    for (int j = 0; j < nz; ++j)
      if (rot[j]) {
        cost += prior * wz * z[j] * z[j];
        if (JtJ) (*JtJ)(j, j) += prior * wz, (*Jtr)[j] -= prior * wz * z[j];
      }
    for (const auto& [c, p, w] : joint_priors) {
      const double d = z[c] - z[p];
      cost += prior * w * d * d;
      if (!JtJ) continue;
      (*JtJ)(c, c) += prior * w, (*JtJ)(p, p) += prior * w, (*JtJ)(c, p) -= prior * w;
      (*Jtr)[c] -= prior * w * d, (*Jtr)[p] += prior * w * d;
    }
    for (int f = 0; f < nk; ++f) {
      const double d = k[f] - k0[f];
      cost += prior * wk * d * d;
      if (JtJ) (*JtJ)(nz + f, nz + f) += prior * wk, (*Jtr)[nz + f] -= prior * wk * d;
    }
    return cost;
  };
  Eigen::MatrixXd JtJ;
  Eigen::VectorXd Jtr;
  double cost = evaluate(r.z, r.k, &JtJ, &Jtr), lambda = 1e-3;
  bool converged = false;
  for (r.iterations = 0; r.iterations < o.max_iterations && !converged; ++r.iterations) {
    Eigen::MatrixXd A = JtJ;
    A.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-9);
    const Eigen::VectorXd step = A.llt().solve(Jtr);
    Eigen::VectorXd z = r.z + step.head(nz), k = r.k;
    if (nk) k += step.tail(nk);
    const double c = evaluate(z, k, nullptr, nullptr);
    if (c < cost) {
      converged = (cost - c) < 1e-8 * cost || step.norm() < 1e-7;
      r.z = z, r.k = k, cost = c, lambda = std::max(1e-9, lambda / 3);
      evaluate(r.z, r.k, &JtJ, &Jtr);
    } else {
      lambda *= 4;
      converged = lambda > 1e8;
    }
  }
  if (o.solve_scale) ApplyScaleFactors(r.k, &model);
  CalcObservation(model, r.z, &kin);
  double ss = 0, ss_centres = 0;
  int n_vis = 0;
  for (int i : vis) {
    const double e2 = (y.segment<3>(3 * i) - kin.m.segment<3>(3 * i)).squaredNorm();
    if (i >= n_real) {
      ss_centres += e2;
      continue;
    }
    ss += e2;
    ++n_vis;
    if (std::sqrt(e2) > r.worst_marker) r.worst_marker = std::sqrt(e2), r.worst_marker_index = i;
  }
  r.rms = std::sqrt(ss / std::max(1, n_vis));
  if (!o.joint_centres.empty()) r.joint_centre_rms = std::sqrt(ss_centres / o.joint_centres.size());
  if (!converged) r.status = ScalingStatus::kIterationLimit;
  else if (r.rms > o.max_rms || r.worst_marker > o.max_marker)
    r.status = ScalingStatus::kResidualTooLarge;
  else if ((r.k.array() < o.k_min).any() || (r.k.array() > o.k_max).any())
    r.status = ScalingStatus::kImplausibleScale;
  else r.status = ScalingStatus::kConverged;
  return r;
}

void AdjustMarkers(const Eigen::Ref<const Eigen::VectorXd>& z,
                   const Eigen::Ref<const Eigen::VectorXd>& y, Model* model) {
  KinematicsWorkspace kin(*model);
  CalcBodyPoses(*model, z, &kin);
  for (int i = 0; i < model->num_markers(); ++i) {
    const auto yi = y.segment<3>(3 * i);
    if (!yi.allFinite()) continue;
    const int b = model->markers[i].body;
    model->markers[i].p_BM = kin.R_WB[b].transpose() * (yi - kin.p_WB[b]);
  }
}

}  // namespace myolive::biomech
