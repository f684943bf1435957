// EkfDT's definitions, for the files that instantiate it (ekf_d.cc: the dynamic EkfD;
// pendulum_plant.cc: the pendulum's fixed sizes).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "server/biomech/ekf_d.h"
#include "server/biomech/ekf_d_process_model_impl.h"
#include "server/biomech/small_dense.h"

namespace myolive::biomech {

template <int NZ, int NT, int NR, int NM>
EkfDT<NZ, NT, NR, NM>::EkfDT(const DynamicPlant& plant, const EkfDOptions& options)
    : plant_(plant),
      model_(plant, options),
      opt_(model_.options()),
      nz_(plant.num_coordinates()),
      nT_(plant.num_efforts()),
      nr_(plant.num_measured_efforts()),
      nm_(plant.num_marker_coordinates()),
      n_(2 * nz_ + nT_),
      k_(nm_ + nr_),
      schedule_(options.threads == 2 && N == Eigen::Dynamic) {
  if ((NZ != D && NZ != nz_) || (NT != D && NT != nT_) || (NR != D && NR != nr_) || (NM != D && NM != nm_))
    throw std::invalid_argument("EKF-D: the plant's sizes differ from the filter's");
  if (opt_.sigma_plate.size() != nr_)
    throw std::invalid_argument("EKF-D: sigma_plate needs one value per measured effort (" +
                                std::to_string(nr_) + ")");
  if (!(opt_.sigma_marker > 0) || (opt_.sigma_plate.array() <= 0).any())
    throw std::invalid_argument("EKF-D: dt and every σ must be positive");
  if (opt_.threads != 1 && opt_.threads != 2) throw std::invalid_argument("EKF-D: threads must be 1 or 2");
  x_.setZero(n_);
  P_.setIdentity(n_, n_);
  m_.setZero(nm_), J_.setZero(nm_, nz_);
  G_.setZero(nz_, n_), X_.setZero(2 * nz_, n_), H_.setZero(nz_, nz_), K_.setZero(2 * nz_, nz_);
  XE_.setZero(2 * nz_, nz_), XEd_.setZero(nz_, nz_);
  ph_.setZero(n_), dz_.setZero(nz_);
  PHt_.setZero(n_, k_), Kt_.setZero(k_, n_), S_k_.setZero(k_, k_), nu_.setZero(k_), R_.setZero(k_);
  llt_ = Eigen::LLT<Eigen::Matrix<double, K, K>>(k_);
  if constexpr (K == Eigen::Dynamic) {
    const int no = nz_ + nr_;
    Gz_.setZero(nz_, nz_), Lo_.setZero(no, no), Poo_.setZero(no, no), Mo_.setZero(no, no), Ro_.setZero(no, no);
    Vo_.setZero(n_, no), Jw_.setZero(nm_, nz_), bo_.setZero(no), do_.setZero(no), wo_.setZero(k_), wnu_.setZero(k_);
  }
}

template <int NZ, int NT, int NR, int NM>
EkfDT<NZ, NT, NR, NM>::~EkfDT() {
  schedule_.Cancel();
}

template <int NZ, int NT, int NR, int NM>
void EkfDT<NZ, NT, NR, NM>::Initialize(const Vec& z, const Vec& zd, const Vec& T, const Vec& p0) {
  if (z.size() != nz_ || zd.size() != nz_ || T.size() != nT_ || p0.size() != n_)
    throw std::invalid_argument("EKF-D: initial state of the wrong size");
  schedule_.Cancel();
  prepared_ = false;
  x_ << z, zd, T;
  P_ = p0.asDiagonal();
}

template <int NZ, int NT, int NR, int NM>
void EkfDT<NZ, NT, NR, NM>::PropagateCovariance() {
  // Φ P Φᵀ = P + X + Xᵀ + X Eᵀ with E = Φ − I (non-zero in the z and ż rows only) and X = E P,
  // from F's blocks: F's ż rows F_ż = [A B D] (A = ∂z̈/∂z, B = ∂z̈/∂ż, zero when simplified;
  // D = ∂z̈/∂T), the others [0 I 0] and 0. With h = Δt²/2 (0 for the first order), F²'s ż rows
  // are [0 A 0] + B F_ż, so E's z rows are Δt [0 I 0] + h F_ż and its ż rows
  // Δt F_ż + h ([0 A 0] + B F_ż). With G = F_ż P, H = F_ż Gᵀ (= F_ż P F_żᵀ) and
  // K = X F_żᵀ = E Gᵀ (P symmetric):
  //   X_z = Δt P_ż· + h G,            X_ż = Δt G + h (A P_ż· + B G),
  //   K_z = Δt G_·żᵀ + h H,            K_ż = Δt H + h (A G_·żᵀ + B H),
  //   X E_zᵀ = Δt X_·ż + h K,          X_ż E_żᵀ = Δt K_ż + h (X_żż Aᵀ + K_ż Bᵀ).
  // Only P's lower triangle is updated exactly (X E_żᵀ's z rows lie above the diagonal); the
  // caller copies it up.
  const double dt = opt_.dt;
  const bool full = opt_.linearization == EkfDLinearization::kFull;
  const bool second = opt_.transition == EkfDTransition::kSecondOrder;
  const double h = second ? 0.5 * dt * dt : 0.0;
  const auto Fzd = model_.F().template middleRows<NZ>(nz_, nz_);
  const auto A = Fzd.template leftCols<NZ>(nz_);
  const auto B = Fzd.template middleCols<NZ>(nz_, nz_);
  const auto Dm = Fzd.template rightCols<NT>(nT_);
  const auto Pzd = P_.template middleRows<NZ>(nz_, nz_);
  if (full)
    G_.noalias() = ekf_d_detail::Prod(Fzd, P_);
  else
    G_.noalias() = ekf_d_detail::Prod(Dm, P_.template bottomRows<NT>(nT_));
  auto Xz = X_.template topRows<NZ>(nz_);
  auto Xzd = X_.template bottomRows<NZ>(nz_);
  Xz = dt * Pzd + h * G_;
  Xzd = dt * G_;
  if (full && second) {
    Xzd.noalias() += h * ekf_d_detail::Prod(A, Pzd);
    Xzd.noalias() += h * ekf_d_detail::Prod(B, G_);
  }
  if (full)
    H_.noalias() = ekf_d_detail::Prod(G_, Fzd.transpose());
  else
    H_.noalias() = ekf_d_detail::Prod(G_.template rightCols<NT>(nT_), Dm.transpose());
  const auto Gzd = G_.template middleCols<NZ>(nz_, nz_);
  auto Kz = K_.template topRows<NZ>(nz_);
  auto Kzd = K_.template bottomRows<NZ>(nz_);
  Kz = dt * Gzd.transpose() + h * H_;
  Kzd = dt * H_;
  if (full && second) {
    Kzd.noalias() += h * ekf_d_detail::Prod(A, Gzd.transpose());
    Kzd.noalias() += h * ekf_d_detail::Prod(B, H_);
  }
  XE_ = dt * X_.template middleCols<NZ>(nz_, nz_) + h * K_;
  XEd_ = dt * Kzd;
  if (full && second) {
    XEd_.noalias() += h * ekf_d_detail::Prod(Xzd.template middleCols<NZ>(nz_, nz_), A.transpose());
    XEd_.noalias() += h * ekf_d_detail::Prod(Kzd, B.transpose());
  }
  // P + X + Xᵀ on the lower triangle: the z and ż rows' corner from both, the rows below from Xᵀ.
  const int n2 = 2 * nz_;
  for (int j = 0; j < n2; ++j)
    P_.col(j).segment(j, n2 - j) += X_.col(j).segment(j, n2 - j) + X_.row(j).segment(j, n2 - j).transpose();
  P_.template bottomLeftCorner<NT, N2>(nT_, n2) += X_.template rightCols<NT>(nT_).transpose();
  P_.template topLeftCorner<N2, NZ>(n2, nz_) += XE_;
  P_.template block<NZ, NZ>(nz_, nz_, nz_, nz_) += XEd_;
}

template <int NZ, int NT, int NR, int NM>
void EkfDT<NZ, NT, NR, NM>::AfterTheGate() {
  if (opt_.linearization == EkfDLinearization::kFull) model_.Integrate(&x_);
  if (y_next_) PrepareMarkers(*y_next_);
}

template <int NZ, int NT, int NR, int NM>
EkfDSchedule::Task EkfDT<NZ, NT, NR, NM>::Ahead() {
  EkfDSchedule::Task t;
  t.first = [](void* f) { static_cast<EkfDT*>(f)->model_.Linearize(static_cast<EkfDT*>(f)->x_); };
  t.second = [](void* f) { static_cast<EkfDT*>(f)->model_.Transition(); };
  t.after_gate = [](void* f) { static_cast<EkfDT*>(f)->AfterTheGate(); };
  t.self = this;
  return t;
}

template <int NZ, int NT, int NR, int NM>
void EkfDT<NZ, NT, NR, NM>::Predict() {
  PredictWith(nullptr);
}

template <int NZ, int NT, int NR, int NM>
void EkfDT<NZ, NT, NR, NM>::Predict(const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (y.size() != nm_) throw std::invalid_argument("EKF-D: measurement of the wrong size");
  PredictWith(&y);
}

template <int NZ, int NT, int NR, int NM>
void EkfDT<NZ, NT, NR, NM>::PredictWith(const Eigen::Ref<const Eigen::VectorXd>* y) {
  prepared_ = false;
  if (opt_.transition != EkfDTransition::kExponential) {
    // Disjoint data: Linearize reads x_ and writes F (and the plant's workspace); Transition
    // reads F and writes Q_k (and the plant's workspace for D⁺, which Integrate's Accelerations
    // leaves alone); Integrate writes x_; PrepareMarkers reads the integrated z and writes the
    // correction's marker terms; PropagateCovariance reads F and writes P_. With the simplified
    // F the caller integrates (Φ P Φᵀ is cheap), with the full F the helper.
    const bool simplified = opt_.linearization == EkfDLinearization::kSimplified;
    y_next_ = y;
    if (schedule_.two_threads()) {
      if (!schedule_.ahead()) schedule_.Launch(Ahead());  // else launched by the last correction
      if (simplified) schedule_.AwaitFirst(), model_.Integrate(&x_);
      schedule_.OpenGate();
      schedule_.AwaitFirst();
      PropagateCovariance();
      schedule_.Finish();
    } else {
      model_.Linearize(x_);
      model_.Transition();
      if (simplified) model_.Integrate(&x_);
      PropagateCovariance();
      AfterTheGate();
    }
    y_next_ = nullptr;
    // Q_k by Eq. 19 is non-zero in the ż and T rows and columns only.
    const int m = n_ - nz_;
    P_.bottomRightCorner(m, m).template triangularView<Eigen::Lower>() += model_.Qk().bottomRightCorner(m, m);
    ekf_d_detail::CopyLowerToUpper(&P_);
  } else {
    model_.Linearize(x_);
    model_.Transition();
    model_.Integrate(&x_);
    const MatN& Phi = model_.ExponentialPhi();
    MatN tmp = Phi * P_;
    P_.noalias() = tmp * Phi.transpose();
    P_ += model_.Qk();
    ekf_d_detail::Symmetrize(&P_);
    if (y) PrepareMarkers(*y);
  }
  prepared_ = y != nullptr;
}

template <int NZ, int NT, int NR, int NM>
void EkfDT<NZ, NT, NR, NM>::PrepareMarkers(const Eigen::Ref<const Eigen::VectorXd>& y) {
  plant_.Markers(x_.template head<NZ>(nz_), m_, J_);
  const double rm = opt_.sigma_marker * opt_.sigma_marker;
  for (int i = 0; i < nm_; ++i) {
    const bool seen = std::isfinite(y[i]);
    nu_[i] = seen ? y[i] - m_[i] : 0;
    R_[i] = seen ? rm : 1e20;
  }
  if constexpr (K == Eigen::Dynamic) {
    // The information form's marker terms (CorrectInInformationForm): G_z = Jᵀ W J = L_z L_zᵀ
    // and b_z = Jᵀ W ν.
    auto w = wo_.head(nm_);
    w = R_.head(nm_).cwiseInverse();
    Jw_ = w.cwiseSqrt().asDiagonal() * J_;
    Gz_.setZero();
    Gz_.template selfadjointView<Eigen::Lower>().rankUpdate(Jw_.transpose());
    wnu_.head(nm_) = w.cwiseProduct(nu_.head(nm_));
    bo_.head(nz_).noalias() = J_.transpose() * wnu_.head(nm_);
    gz_ok_ = CholeskyInPlace(Gz_);
  }
}

template <int NZ, int NT, int NR, int NM>
bool EkfDT<NZ, NT, NR, NM>::Correct(const Eigen::Ref<const Eigen::VectorXd>& y,
                                    const Eigen::Ref<const Eigen::VectorXd>& r) {
  if (y.size() != nm_ || r.size() != nr_) throw std::invalid_argument("EKF-D: measurement of the wrong size");
  schedule_.Cancel();  // a second correction without a prediction: x_ changes
  PrepareMarkers(y);
  return Update(r);
}

template <int NZ, int NT, int NR, int NM>
bool EkfDT<NZ, NT, NR, NM>::Correct(const Eigen::Ref<const Eigen::VectorXd>& r) {
  if (!prepared_) throw std::logic_error("EKF-D: Correct(r) must follow Predict(y)");
  if (r.size() != nr_) throw std::invalid_argument("EKF-D: measurement of the wrong size");
  return Update(r);
}

template <int NZ, int NT, int NR, int NM>
bool EkfDT<NZ, NT, NR, NM>::Correct(const Eigen::Ref<const Eigen::VectorXd>& r, const EffortRows& rows) {
  if (!prepared_) throw std::logic_error("EKF-D: Correct(r) must follow Predict(y)");
  if (r.size() != nr_ || rows.H.cols() != nr_ || rows.rows > rows.H.rows())
    throw std::invalid_argument("EKF-D: measurement of the wrong size");
  if (!ApplyEffortRows(rows)) return prepared_ = false;
  return Update(r);
}

template <int NZ, int NT, int NR, int NM>
bool EkfDT<NZ, NT, NR, NM>::ApplyEffortRows(const EffortRows& rows) {
  if (rows.rows == 0) return true;
  for (int i = 0; i < rows.rows; ++i)
    if (!(rows.var[i] > 0)) return false;  // before any update: the state stays untouched
  dz_ = x_.template head<NZ>(nz_);
  const int t0 = n_ - nr_;
  for (int i = 0; i < rows.rows; ++i) {
    const auto h = rows.H.row(i);
    ph_.noalias() = P_.template rightCols<NR>(nr_) * h.transpose();
    const double s = h.dot(ph_.tail(nr_)) + rows.var[i];  // > 0: P is positive semi-definite
    x_ += ph_ * ((rows.y[i] - h.dot(x_.segment(t0, nr_))) / s);
    P_.template selfadjointView<Eigen::Lower>().rankUpdate(ph_, -1 / s);
    ekf_d_detail::CopyLowerToUpper(&P_);
  }
  // The markers' innovations at the updated z (their model stays linearized at the prediction).
  dz_ = x_.template head<NZ>(nz_) - dz_;
  nu_.template head<NM>(nm_).noalias() -= J_ * dz_;
  for (int i = 0; i < nm_; ++i)
    if (!(R_[i] < 1e20)) nu_[i] = 0;
  if constexpr (K == Eigen::Dynamic) {
    wnu_.head(nm_) = wo_.head(nm_).cwiseProduct(nu_.head(nm_));
    bo_.head(nz_).noalias() = J_.transpose() * wnu_.head(nm_);
  }
  return true;
}

template <int NZ, int NT, int NR, int NM>
bool EkfDT<NZ, NT, NR, NM>::Update(const Eigen::Ref<const Eigen::VectorXd>& r) {
  prepared_ = false;
  // H = [[J 0 0], [0 0 I_r]] (the measured efforts are T's last n_r): P Hᵀ and S = H P Hᵀ + R
  // by columns and rows of P.
  for (int j = 0; j < nr_; ++j) {  // a reaction no plate measures (NaN): no weight
    const bool seen = std::isfinite(r[j]);
    nu_[nm_ + j] = seen ? r[j] - x_[n_ - nr_ + j] : 0;
    R_[nm_ + j] = seen ? opt_.sigma_plate[j] * opt_.sigma_plate[j] : 1e20;
  }
  if constexpr (K != Eigen::Dynamic) {
    // Small filter: the measurements one at a time (R is diagonal and H, ν are the prior's,
    // so this equals the joint update), each a rank-one update without any factorization;
    // unseen ones skipped.
    x_prior_ = x_, P_prior_ = P_;
    Eigen::Matrix<double, N, 1> ph;
    for (int i = 0; i < k_; ++i) {
      if (!(R_[i] < 1e20)) continue;
      double hx = 0;
      if (i < nm_) {
        ph.noalias() = ekf_d_detail::Prod(P_.template leftCols<NZ>(nz_), J_.row(i).transpose());
        hx = J_.row(i).dot(x_.template head<NZ>(nz_) - x_prior_.template head<NZ>(nz_));
      } else {
        const int c = n_ - nr_ + (i - nm_);
        ph = P_.col(c);
        hx = x_[c] - x_prior_[c];
      }
      const double h_ph = i < nm_ ? J_.row(i).dot(ph.template head<NZ>(nz_)) : ph[n_ - nr_ + (i - nm_)];
      const double sv = h_ph + R_[i];
      if (!(sv > 0)) {
        x_ = x_prior_, P_ = P_prior_;
        return false;
      }
      x_ += ph * ((nu_[i] - hx) / sv);
      P_.noalias() -= (ph / sv) * ph.transpose();
    }
  } else if (!gz_ok_ || !CorrectInInformationForm()) {
    // G singular (markers missing, no priors): the joint update over all k measurements.
    PHt_.template leftCols<NM>(nm_).noalias() = P_.template leftCols<NZ>(nz_) * J_.transpose();
    PHt_.template rightCols<NR>(nr_) = P_.template rightCols<NR>(nr_);
    S_k_.template topRows<NM>(nm_).noalias() = J_ * PHt_.template topRows<NZ>(nz_);
    S_k_.template bottomRows<NR>(nr_) = PHt_.template bottomRows<NR>(nr_);
    S_k_.diagonal() += R_;
    llt_.compute(S_k_);
    if (llt_.info() != Eigen::Success) return false;
    Kt_ = PHt_.transpose();
    llt_.solveInPlace(Kt_);  // Kᵀ = S⁻¹ (P Hᵀ)ᵀ
    x_.noalias() += Kt_.transpose() * nu_;
    P_.noalias() -= PHt_ * Kt_;
  } else {
    return true;  // P_ symmetric by construction
  }
  ekf_d_detail::Symmetrize(&P_);
  return true;
}

template <int NZ, int NT, int NR, int NM>
bool EkfDT<NZ, NT, NR, NM>::CorrectInInformationForm() {
  // The measurements see only o = [z; the measured efforts] (n_o = n_z + n_r ≪ k): with the
  // information G = H_oᵀ R⁻¹ H_o = L Lᵀ and b = H_oᵀ R⁻¹ ν (the form of the EKF-K's correction,
  // ekf_k.cc): M = I + Lᵀ P_oo L = C Cᵀ, V = P_{·o} L C⁻ᵀ, then P ← P − V Vᵀ and
  // Δx = V C⁻¹ L⁻¹ b — O(n² n_o) instead of O(n² k + k³) for the k × k innovation covariance.
  // G is block diagonal (the plates see T_r alone, R diagonal): L = diag(L_z, W_r^½), L_z and
  // b's z part from PrepareMarkers.
  schedule_.Wake();  // if asleep, spinning by the time the estimate is final
  const int t0 = n_ - nr_;
  wo_.tail(nr_) = R_.tail(nr_).cwiseInverse();
  const auto& w = wo_;
  bo_.tail(nr_) = w.tail(nr_).cwiseProduct(nu_.tail(nr_));
  const auto Lz = Gz_.template triangularView<Eigen::Lower>();
  Lo_.topLeftCorner(nz_, nz_) = Lz;
  Lo_.bottomRightCorner(nr_, nr_).diagonal() = w.tail(nr_).cwiseSqrt();
  // P_{·o}: the z columns and the measured efforts' columns.
  const auto Pcz = P_.leftCols(nz_);
  const auto Pcr = P_.rightCols(nr_);
  Poo_.topLeftCorner(nz_, nz_) = Pcz.topRows(nz_);
  Poo_.bottomLeftCorner(nr_, nz_) = Pcz.middleRows(t0, nr_);
  Poo_.topRightCorner(nz_, nr_) = Pcr.topRows(nz_);
  Poo_.bottomRightCorner(nr_, nr_) = Pcr.middleRows(t0, nr_);
  Ro_.noalias() = Poo_ * Lo_.template triangularView<Eigen::Lower>();   // P_oo L
  Mo_.template triangularView<Eigen::Lower>() = Lo_.transpose() * Ro_;  // Lᵀ P_oo L (lower)
  Mo_.diagonal().array() += 1.0;
  if (!CholeskyInPlace(Mo_)) return false;  // C
  Ro_ = Lo_;
  SolveLowerTransposedOnTheRight(Mo_, Ro_);  // L C⁻ᵀ
  // Δx = V C⁻¹L⁻¹b = P_{·o} (L C⁻ᵀ C⁻¹L⁻¹b) first: with the estimate final, a helper starts the
  // next prediction's linearization and Q_k while the caller forms V and P − V Vᵀ. (V in halves
  // on two threads took as long as on one: both halves pull P and L C⁻ᵀ from the caller's cache.)
  Lz.solveInPlace(bo_.head(nz_));  // L⁻¹ b
  bo_.tail(nr_).array() /= w.tail(nr_).array().sqrt();
  Mo_.template triangularView<Eigen::Lower>().solveInPlace(bo_);  // C⁻¹ L⁻¹ b
  do_.noalias() = Ro_ * bo_;
  x_.noalias() += P_.leftCols(nz_) * do_.head(nz_);
  x_.noalias() += P_.rightCols(nr_) * do_.tail(nr_);
  if (schedule_.two_threads() && opt_.transition != EkfDTransition::kExponential) schedule_.Launch(Ahead());
  Vo_.noalias() = P_.leftCols(nz_) * Ro_.topRows(nz_);
  Vo_.noalias() += P_.rightCols(nr_) * Ro_.bottomRows(nr_);
  P_.template selfadjointView<Eigen::Lower>().rankUpdate(Vo_, -1.0);
  ekf_d_detail::CopyLowerToUpper(&P_);
  return true;
}

}  // namespace myolive::biomech
