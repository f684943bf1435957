#include "server/biomech/ekf_k.h"

#include <cmath>

#include "server/biomech/small_dense.h"

namespace myolive::biomech {

EkfK::EkfK(const Model& model, const EkfKOptions& options)
    : n_(model.num_dofs), nm_(model.num_markers()), order_(options.order == 2 ? 2 : 3),
      opt_(options), x_(Eigen::VectorXd::Zero(order_ * n_)),
      q_(Eigen::VectorXd::Constant(n_, options.sigma_w2)),
      P_(Eigen::MatrixXd::Zero(order_ * n_, order_ * n_)),
      marker_w_(nm_), Hv_(3 * nm_, n_), G_(n_, n_), A_(n_, n_), T_(n_, n_), R_(n_, n_),
      V_(order_ * n_, n_),
      b_(n_), v_(3 * nm_), dx_(3 * n_) {
  if (options.sigma_w2_per_dof.size() == n_) q_ = options.sigma_w2_per_dof;
  prior_w_.assign(n_, 1.0 / options.prior_sigma2);
  for (const Body& b : model.bodies) {
    if (b.joint == JointType::kFree)
      for (int i = 0; i < 3; ++i) prior_w_[b.first_dof + i] = 0;  // translations: no prior
    if (!HasAbsoluteOrientation(b.joint))
      for (int i = 0; i < b.num_dofs; ++i)
        prior_w_[b.first_dof + i] = 1.0 / options.prior_sigma2_relative;
    if (b.joint == JointType::kSpherical && b.parent >= 0) {
      const Body& P = model.bodies[b.parent];
      if (!HasAbsoluteOrientation(P.joint)) continue;
      const int pd = P.first_dof + (P.joint == JointType::kFree ? 3 : 0);
      relative_.push_back({b.first_dof + 2, pd + 2, 1.0 / options.prior_sigma2_axial});
      const long body = &b - model.bodies.data();
      int own = 0;
      for (const Marker& m : model.markers) own += m.body == body;
      if (own < 2)
        for (int i = 0; i < 2; ++i)
          relative_.push_back({b.first_dof + i, pd + i, 1.0 / options.prior_sigma2_undetermined});
    }
  }
  for (int i = 0; i < nm_; ++i) {
    const double s = model.markers[i].sigma;
    marker_w_[i] = 1.0 / (s > 0 ? s * s : options.sigma_m2);
  }
}

void EkfK::Initialize(const Eigen::Ref<const Eigen::VectorXd>& z0) {
  x_.setZero();
  x_.head(n_) = z0;
  P_.setZero();
  P_.diagonal().head(n_).setConstant(opt_.p0_position);
  P_.diagonal().segment(n_, n_).setConstant(opt_.p0_velocity);
  if (order_ == 3) P_.diagonal().tail(n_).setConstant(opt_.p0_acceleration);
}

void EkfK::Predict(double dt) {
  const double h = 0.5 * dt * dt;
  if (order_ == 2) {  // Φ = [1 Δt; 0 1], Γ = [½Δt², Δt]: w is the acceleration over the step
    x_.head(n_) += dt * x_.tail(n_);
    P_.topRows(n_) += dt * P_.bottomRows(n_);
    P_.leftCols(n_) += dt * P_.rightCols(n_);
    const double g[2] = {h, dt};
    for (int i = 0; i < n_; ++i)
      for (int a = 0; a < 2; ++a)
        for (int c = 0; c < 2; ++c) P_(a * n_ + i, c * n_ + i) += q_[i] * g[a] * g[c];
    return;
  }
  // x ← Φ x (Eq. 2), per coordinate.
  x_.head(n_) += dt * x_.segment(n_, n_) + h * x_.tail(n_);
  x_.segment(n_, n_) += dt * x_.tail(n_);
  // P ← Φ P Φᵀ: Φ acts on 52-row (then 52-column) blocks with scalars, one block pass each.
  P_.topRows(n_) += dt * P_.middleRows(n_, n_) + h * P_.bottomRows(n_);
  P_.middleRows(n_, n_) += dt * P_.bottomRows(n_);
  P_.leftCols(n_) += dt * P_.middleCols(n_, n_) + h * P_.rightCols(n_);
  P_.middleCols(n_, n_) += dt * P_.rightCols(n_);
  // Q = σ_w² Γ Γᵀ with Γ = [½Δt², Δt, 1] (Eq. 3).
  const double g[3] = {h, dt, 1.0};
  for (int i = 0; i < n_; ++i)
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) P_(a * n_ + i, c * n_ + i) += q_[i] * g[a] * g[c];
}

CorrectStatus EkfK::Correct(const Model& model, const KinematicsWorkspace& kin,
                            const Eigen::Ref<const Eigen::VectorXd>& y) {
  (void)model;
  // Visible markers: rows of H and innovations, scaled by 1/σ (R^{-1/2}).
  int m = 0;
  for (int i = 0; i < nm_; ++i) {
    const auto yi = y.segment<3>(3 * i);
    if (!yi.allFinite()) continue;
    const double s = std::sqrt(marker_w_[i]);
    Hv_.middleRows(3 * m, 3) = s * kin.H.middleRows(3 * i, 3);
    v_.segment<3>(3 * m) = s * (yi - kin.m.segment<3>(3 * i));
    ++m;
  }
  last_used_ = m;
  if (m == 0) return CorrectStatus::kNoMarkers;
  const auto H = Hv_.topRows(3 * m);
  const auto nu = v_.head(3 * m);
  // G = Hᵀ R⁻¹ H, b = Hᵀ R⁻¹ ν, plus the weak prior z_j ~ N(0, σ_p²) on rotations.
  G_.setZero();
  G_.selfadjointView<Eigen::Lower>().rankUpdate(H.transpose());
  b_.noalias() = H.transpose() * nu;
  const auto z = x_.head(n_);
  for (int j = 0; j < n_; ++j) {
    G_(j, j) += prior_w_[j];
    b_[j] -= z[j] * prior_w_[j];
  }
  for (const auto& [c, p, wa] : relative_) {  // pseudo-measurement z_c − z_p ~ N(0, 1/w)
    const double d = z[c] - z[p];
    G_(c, c) += wa, G_(p, p) += wa;
    G_(std::max(c, p), std::min(c, p)) -= wa;  // lower triangle
    b_[c] -= wa * d, b_[p] += wa * d;
  }
  if (!CholeskyInPlace(G_)) return CorrectStatus::kNumericalFailure;  // G = L Lᵀ
  // (P_zz + G⁻¹)⁻¹ = L (I + Lᵀ P_zz L)⁻¹ Lᵀ: no explicit G⁻¹. With M = I + Lᵀ P_zz L = C Cᵀ
  // and R = L C⁻ᵀ: P_{·z} (P_zz + G⁻¹)⁻¹ P_{z·} = V Vᵀ with V = P_{·z} R, one dense product.
  auto L = G_.triangularView<Eigen::Lower>();
  T_.noalias() = P_.topLeftCorner(n_, n_) * L;
  A_.noalias() = L.transpose() * T_;
  A_.diagonal().array() += 1.0;
  if (!CholeskyInPlace(A_)) return CorrectStatus::kNumericalFailure;  // M = C Cᵀ
  auto C = A_.triangularView<Eigen::Lower>();
  R_ = L;
  C.transpose().solveInPlace<Eigen::OnTheRight>(R_);  // R = L C⁻ᵀ
  V_.noalias() = P_.leftCols(n_) * R_;
  // State: Δx = P_{·z} (P_zz + G⁻¹)⁻¹ G⁻¹ b = P_{·z} L M⁻¹ L⁻¹ b = V C⁻¹ L⁻¹ b.
  Eigen::Map<Eigen::VectorXd> w(dx_.data(), n_), u(dx_.data() + n_, n_);
  w = b_;
  L.solveInPlace(w);          // w = L⁻¹ b
  u = w;
  C.solveInPlace(u);          // u = C⁻¹ w
  // Normalized innovation squared (a diagnostic; the priors' rows are left out of ν):
  // νᵀS⁻¹ν = νᵀν − bᵀ(P⁻¹ + G)⁻¹b, and (P⁻¹ + G)⁻¹ = L⁻ᵀ (I − M⁻¹) L⁻¹: νᵀν − wᵀw + |C⁻¹w|².
  last_nis_ = (nu.squaredNorm() - (w.squaredNorm() - u.squaredNorm())) / (3 * m);
  x_.noalias() += V_ * u;
  P_.selfadjointView<Eigen::Lower>().rankUpdate(V_, -1.0);
  P_.triangularView<Eigen::StrictlyUpper>() = P_.transpose();
  return CorrectStatus::kUpdated;
}

double EkfK::CorrectionMultiplyAdds(int markers) const {
  const double n = n_, m = 3.0 * markers, N = 1.0 * order_ * n_;
  return m * n * n / 2        // G = Hᵀ H (lower)
         + n * n * n / 6      // Cholesky of G = L Lᵀ
         + n * n * n / 2      // T = P_zz L
         + n * n * n / 2      // M = I + Lᵀ T
         + n * n * n / 6      // Cholesky of M = C Cᵀ
         + n * n * n / 2      // R = L C⁻ᵀ
         + N * n * n          // V = P_{·z} R
         + N * N * n / 2      // P −= V Vᵀ (lower)
         + m * n + 3 * n * n + N * n;  // b, solves, x update
}

}  // namespace myolive::biomech
