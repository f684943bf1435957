#include "server/biomech/ground_support.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace myolive::biomech {

using Eigen::Vector3d;

namespace {
Eigen::Matrix3d Cross(const Vector3d& r) {  // [r]×: [r]× F = r × F
  Eigen::Matrix3d m;
  m << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return m;
}
}  // namespace

GroundSupport::GroundSupport(const Model& model, const FullBodyPlant& plant)
    : model_(model),
      plant_(plant),
      nf_(static_cast<int>(model.feet.size())),
      lowest_(3 * model.feet.size(), INFINITY),
      contact_(2 * model.feet.size(), false),
      air_(model.feet.size(), false) {
  if (nf_ != 2) throw std::invalid_argument("ground support: the model needs two feet");
}

void GroundSupport::Reset() {
  std::fill(contact_.begin(), contact_.end(), false);
  std::fill(air_.begin(), air_.end(), false);
}

void GroundSupport::Observe(const KinematicsWorkspace& kin) {
  for (int s = 0; s < nf_; ++s) {
    const int b = model_.feet[s];
    double slowest = INFINITY;
    for (int c = 0; c < FullBodyPlant::kContactPoints; ++c) {
      const Vector3d r = kin.R_WB[b] * plant_.ContactPoint(s, c);
      const double height = (kin.p_WB[b] + r).z();
      const Vector3d v = kin.v_WBo[b] + kin.w_WB[b].cross(r);
      const double speed = v.norm();
      double& low = lowest_[2 * s + c];
      low = std::min(low, height);
      slowest = std::min(slowest, speed);
      char& on = contact_[2 * s + c];
      on = height < low + kHeight && v.z() < kRise && speed < (on ? kOffSpeed : kOnSpeed);
    }
    double& low = lowest_[2 * nf_ + s];
    low = std::min(low, kin.p_WB[b].z());
    air_[s] = !on_ground(s) && (kin.p_WB[b].z() > low + kAirborne || slowest > kLanding);
  }
}

void GroundSupport::ContactRows(const KinematicsWorkspace& kin, Eigen::Ref<Eigen::VectorXd> y) const {
  if (plant_.num_contact_rows() == 0) return;
  const double w = plant_.contact_weight();
  for (int s = 0; s < nf_; ++s)
    for (int c = 0; c < FullBodyPlant::kContactPoints; ++c) {
      auto row = y.segment<3>(plant_.contact_row(s, c));
      const int b = model_.feet[s];
      if (contact_[2 * s + c])
        row = w * (kin.p_WB[b] + kin.R_WB[b] * plant_.ContactPoint(s, c));
      else
        row.setConstant(NAN);
    }
}

void GroundSupport::SplitRows(const KinematicsWorkspace& kin, const Eigen::Ref<const Eigen::VectorXd>& T,
                              const Foot* feet, EffortRows* rows) const {
  rows->rows = 0;
  for (int s = 0; s < nf_; ++s)
    if (feet[s] != Foot::kFree) return;
  const int nr = 6 * nf_, t0 = static_cast<int>(T.size()) - nr;
  double Fz[2];
  for (int s = 0; s < nf_; ++s) Fz[s] = std::max(T[t0 + 6 * s + 2], 0.0);
  for (int s = 0; s < nf_; ++s) {
    // The moment about the foot's contact points' centre g: n_g = n_a − (g − p_a) × F.
    const int b = model_.feet[s];
    Vector3d g = Vector3d::Zero();
    int n = 0;
    for (int c = 0; c < FullBodyPlant::kContactPoints; ++c)
      if (in_contact(s, c)) g += kin.R_WB[b] * plant_.ContactPoint(s, c), ++n;
    if (n == 0) {  // landing or lifting: the lower point
      const Vector3d heel = kin.R_WB[b] * plant_.ContactPoint(s, 0), ball = kin.R_WB[b] * plant_.ContactPoint(s, 1);
      g = heel.z() < ball.z() ? heel : ball, n = 1;
    }
    const Eigen::Matrix3d rx = Cross(g / n);  // g from the ankle
    const double sigma_n = kSigmaCop * std::max(Fz[s], 50.0);
    for (int k = 0; k < 3; ++k) {
      auto h = rows->H.row(rows->rows);
      h.setZero();
      h.segment<3>(6 * s) = -rx.row(k);
      h[6 * s + 3 + k] = 1;
      rows->y[rows->rows] = 0;
      rows->var[rows->rows] = k < 2 ? sigma_n * sigma_n : kSigmaFreeMoment * kSigmaFreeMoment;
      ++rows->rows;
    }
  }
  // Parallel forces: (1 − ρ) F₁ₕ − ρ F₂ₕ = 0 with ρ = F₁z / (F₁z + F₂z) at the prediction.
  const double rho = Fz[0] + Fz[1] > 0 ? Fz[0] / (Fz[0] + Fz[1]) : 0.5;
  for (int k = 0; k < 2; ++k) {
    auto h = rows->H.row(rows->rows);
    h.setZero();
    h[k] = 1 - rho;
    h[6 + k] = -rho;
    rows->y[rows->rows] = 0;
    rows->var[rows->rows] = kSigmaShear * kSigmaShear;
    ++rows->rows;
  }
}

void GroundSupport::Rows(const KinematicsWorkspace& kin, const Eigen::Ref<const Eigen::VectorXd>& T,
                         const Eigen::Vector3d& P, const Eigen::Ref<const Eigen::VectorXd>& residual, const Foot* feet,
                         EffortRows* rows) const {
  SplitRows(kin, T, feet, rows);
  ResidualRows(kin, P, residual, feet, rows);
}

void GroundSupport::ResidualRows(const KinematicsWorkspace& kin, const Eigen::Vector3d& P,
                                 const Eigen::Ref<const Eigen::VectorXd>& residual, const Foot* feet,
                                 EffortRows* rows) const {
  bool any = false;
  for (int s = 0; s < nf_; ++s) any |= feet[s] == Foot::kFree;
  if (!any || !residual.allFinite()) return;
  const int r0 = rows->rows;
  for (int i = 0; i < 6; ++i) {
    rows->H.row(r0 + i).setZero();
    rows->y[r0 + i] = residual[i];
    rows->var[r0 + i] = i < 3 ? kSigmaResidualForce * kSigmaResidualForce : kSigmaResidualMoment * kSigmaResidualMoment;
  }
  // Σ F_s = F_res; Σ n_a,s + (a_s − P) × F_s = n_res.
  for (int s = 0; s < nf_; ++s) {
    if (feet[s] != Foot::kFree) continue;
    rows->H.block<3, 3>(r0, 6 * s).setIdentity();
    rows->H.block<3, 3>(r0 + 3, 6 * s + 3).setIdentity();
    rows->H.block<3, 3>(r0 + 3, 6 * s) = Cross(kin.p_WB[model_.feet[s]] - P);
  }
  rows->rows += 6;
}

}  // namespace myolive::biomech
