// EkfDProcessModel's definitions and the EKF-D's small matrix helpers, for the files that
// instantiate the filter (ekf_d_impl.h).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "server/biomech/ekf_d_process_model.h"

namespace myolive::biomech {

namespace ekf_d_detail {
// a·b, coefficient-based when every size is fixed (the small filter: no blocked-GEMM overhead).
template <class A, class B>
auto Prod(const A& a, const B& b) {
  if constexpr (A::RowsAtCompileTime != Eigen::Dynamic && A::ColsAtCompileTime != Eigen::Dynamic &&
                B::ColsAtCompileTime != Eigen::Dynamic)
    return a.lazyProduct(b);
  else
    return a * b;
}

// The upper triangle from the lower (after a product that updated only the lower one).
template <class M>
void CopyLowerToUpper(M* A) {
  for (int j = 1; j < A->cols(); ++j) A->col(j).head(j) = A->row(j).head(j).transpose();
}

template <class M>
void Symmetrize(M* A) {
  for (int j = 0; j < A->cols(); ++j)
    for (int i = 0; i < j; ++i) (*A)(i, j) = (*A)(j, i) = 0.5 * ((*A)(i, j) + (*A)(j, i));
}
}  // namespace ekf_d_detail

template <int NZ, int NT>
EkfDProcessModel<NZ, NT>::EkfDProcessModel(const DynamicPlant& plant, const EkfDOptions& options)
    : plant_(plant), opt_(options), nz_(plant.num_coordinates()), nT_(plant.num_efforts()), n_(2 * nz_ + nT_) {
  if (opt_.sigma_t.size() != nT_)
    throw std::invalid_argument("EKF-D: sigma_t needs one value per effort (" + std::to_string(nT_) + ")");
  if (!(opt_.dt > 0) || (opt_.sigma_t.array() <= 0).any())
    throw std::invalid_argument("EKF-D: dt and every σ must be positive");
  if (opt_.process_noise == EkfDProcessNoise::kVanLoan) opt_.transition = EkfDTransition::kExponential;
  const double dt = opt_.dt;
  S_ = opt_.density == EkfDNoiseDensity::kVariancePerStep ? Eigen::VectorXd(opt_.sigma_t.array().square() / dt)
                                                           : Eigen::VectorXd(opt_.sigma_t.array().square() * dt);
  if (opt_.effort_noise == EkfDEffortNoise::kAccelerations) {
    if (!(opt_.sigma_a > 0)) throw std::invalid_argument("EKF-D: sigma_a must be positive");
    if (nT_ < nz_) throw std::invalid_argument("EKF-D: acceleration-shaped effort noise needs n_T ≥ n_z");
    const double a2 = opt_.sigma_a * opt_.sigma_a;
    Sa_ = opt_.density == EkfDNoiseDensity::kVariancePerStep ? a2 / dt : a2 * dt;
    ST_.setZero(nT_, nT_), Dp_.setZero(nT_, nz_);
    Z_.setZero(nT_, nT_ - nz_), ZW_.setZero(nT_, nT_ - nz_), ZSZ_.setZero(nT_ - nz_, nT_ - nz_);
  }
  F_.setZero(n_, n_);
  F_.block(0, nz_, nz_, nz_).setIdentity();
  Phi_.setIdentity(n_, n_);
  Qk_.setZero(n_, n_);
  dz_.setZero(nz_, nz_), dzd_.setZero(nz_, nz_), dT_.setZero(nz_, nT_);
  zdd0_.setZero(nz_), zdd1_.setZero(nz_), zp_.setZero(nz_), zdp_.setZero(nz_), z1_.setZero(nz_), zd1_.setZero(nz_);
  T_.setZero(nT_);
  U_.setZero(nz_, nT_);
}

template <int NZ, int NT>
void EkfDProcessModel<NZ, NT>::Linearize(const VecN& x) {
  const bool full = opt_.linearization == EkfDLinearization::kFull;
  plant_.Jacobians(x.template head<NZ>(nz_), x.template segment<NZ>(nz_, nz_), x.template segment<NT>(n_ - nT_, nT_), full,
                   zdd0_, dz_, dzd_, dT_);
  auto rows = F_.template middleRows<NZ>(nz_, nz_);
  if (full) {
    rows.template leftCols<NZ>(nz_) = dz_;
    rows.template middleCols<NZ>(nz_, nz_) = dzd_;
  }
  rows.template rightCols<NT>(nT_) = dT_;
}

template <int NZ, int NT>
void EkfDProcessModel<NZ, NT>::ShapeEffortNoise() {
  // S_T = S_a D⁺D⁺ᵀ + N diag(S) N with N = Z Zᵀ: N diag(S) N = Z (Zᵀ diag(S) Z) Zᵀ, of rank
  // n_T − n_z. The lower triangle, then copied.
  plant_.EffortPseudoInverse(dT_, Dp_, Z_);
  ZW_.noalias() = S_.asDiagonal() * Z_;
  ZSZ_.noalias() = ekf_d_detail::Prod(Z_.transpose(), ZW_);
  ZW_.noalias() = ekf_d_detail::Prod(Z_, ZSZ_);
  ST_.template triangularView<Eigen::Lower>() = ekf_d_detail::Prod(ZW_, Z_.transpose());
  ST_.template selfadjointView<Eigen::Lower>().rankUpdate(Dp_, Sa_);
  ekf_d_detail::CopyLowerToUpper(&ST_);
}

template <int NZ, int NT>
void EkfDProcessModel<NZ, NT>::Transition() {
  const double dt = opt_.dt;
  const bool shaped = opt_.effort_noise == EkfDEffortNoise::kAccelerations;
  if (shaped) ShapeEffortNoise();
  if (opt_.process_noise == EkfDProcessNoise::kVanLoan) {
    // exp([[−F, Q′], [0, Fᵀ]] Δt) = [[·, Φ⁻¹ Q_k], [0, Φᵀ]]. The upper-right block is linear
    // in Q′: scaled to unit size so that it does not set the exponential's scaling.
    const double scale = shaped ? ST_.diagonal().maxCoeff() : S_.maxCoeff();
    Eigen::MatrixXd V = Eigen::MatrixXd::Zero(2 * n_, 2 * n_);
    V.topLeftCorner(n_, n_) = -F_ * dt;
    V.bottomRightCorner(n_, n_) = F_.transpose() * dt;
    if (shaped)
      V.block(n_ - nT_, 2 * n_ - nT_, nT_, nT_) = ST_ * (dt / scale);
    else
      V.block(n_ - nT_, 2 * n_ - nT_, nT_, nT_).diagonal() = S_ * (dt / scale);
    const Eigen::MatrixXd Ex = V.exp();
    Phi_ = Ex.bottomRightCorner(n_, n_).transpose();
    Qk_.noalias() = scale * Phi_ * Ex.topRightCorner(n_, n_);
    ekf_d_detail::Symmetrize(&Qk_);
    return;
  }
  if (opt_.transition == EkfDTransition::kExponential) Phi_ = (F_ * dt).exp();
  // Eq. 19 with Q′ the efforts' density S_T (diag(S), or the shaped one) on T's block:
  // F Q′ = [0; D S_T; 0] with D = ∂z̈/∂T, so Q_k = [[0 0 0], [0 V Δt³/3 U Δt²/2], [0 Uᵀ Δt²/2
  // S_T Δt]] with U = D S_T and V = U Dᵀ. Shaped: D D⁺ = I and D N = 0 make U = S_a D⁺ᵀ and
  // V = S_a I exactly (white acceleration noise of σ_a, by construction).
  auto Qb = Qk_.template block<NZ, NZ>(nz_, nz_, nz_, nz_);
  if (shaped) {
    U_.noalias() = Sa_ * Dp_.transpose();
    Qb.setIdentity();
    Qb *= Sa_ * dt * dt * dt / 3;
    Qk_.template bottomRightCorner<NT, NT>(nT_, nT_) = ST_ * dt;
  } else {
    U_.noalias() = dT_ * S_.asDiagonal();  // a column scaling
    Qb.noalias() = (dt * dt * dt / 3) * ekf_d_detail::Prod(U_, dT_.transpose());
    Qk_.template bottomRightCorner<NT, NT>(nT_, nT_) = (S_ * dt).asDiagonal();
  }
  Qk_.template block<NZ, NT>(nz_, n_ - nT_, nz_, nT_) = (0.5 * dt * dt) * U_;
  Qk_.template block<NT, NZ>(n_ - nT_, nz_, nT_, nz_) = (0.5 * dt * dt) * U_.transpose();
}

template <int NZ, int NT>
typename EkfDProcessModel<NZ, NT>::MatN EkfDProcessModel<NZ, NT>::Phi() const {
  if (opt_.transition == EkfDTransition::kExponential) return Phi_;
  const double dt = opt_.dt;
  MatN Phi = MatN::Identity(n_, n_) + F_ * dt;
  if (opt_.transition == EkfDTransition::kSecondOrder) Phi.noalias() += (0.5 * dt * dt) * F_ * F_;
  return Phi;
}

template <int NZ, int NT>
void EkfDProcessModel<NZ, NT>::Integrate(VecN* xp) {
  VecN& x = *xp;
  const double dt = opt_.dt;
  const auto z = x.template head<NZ>(nz_);
  const auto zd = x.template segment<NZ>(nz_, nz_);
  T_ = x.template segment<NT>(n_ - nT_, nT_);
  switch (opt_.integrator) {
    case EkfDIntegrator::kForwardEuler:
      x.template head<NZ>(nz_) += dt * zd;
      x.template segment<NZ>(nz_, nz_) += dt * zdd0_;
      return;
    case EkfDIntegrator::kHeun:
    case EkfDIntegrator::kTrapezoidal: {
      zp_ = z + dt * zd;
      zdp_ = zd + dt * zdd0_;
      plant_.Accelerations(zp_, zdp_, T_, zdd1_);
      z1_ = z + 0.5 * dt * (zd + zdp_);
      zd1_ = zd + 0.5 * dt * (zdd0_ + zdd1_);
      if (opt_.integrator == EkfDIntegrator::kTrapezoidal) {
        // z₁ = z + Δt/2 (ż + ż₁), ż₁ = ż + Δt/2 (z̈ + z̈(z₁, ż₁)) by fixed-point iteration.
        for (int it = 0; it < opt_.trapezoid_max_iterations; ++it) {
          plant_.Accelerations(z1_, zd1_, T_, zdd1_);
          zdp_ = zd + 0.5 * dt * (zdd0_ + zdd1_);
          const double change = (zdp_ - zd1_).template lpNorm<Eigen::Infinity>();
          zd1_ = zdp_;
          z1_ = z + 0.5 * dt * (zd + zd1_);
          if (change < opt_.trapezoid_tolerance) break;
        }
      }
      x.template head<NZ>(nz_) = z1_;
      x.template segment<NZ>(nz_, nz_) = zd1_;
      return;
    }
  }
}

}  // namespace myolive::biomech
