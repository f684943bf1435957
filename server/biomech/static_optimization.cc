#include "server/biomech/static_optimization.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace myolive::biomech {

const char* ToString(StaticOptimizationStatus s) {
  switch (s) {
    case StaticOptimizationStatus::kConverged: return "converged";
    case StaticOptimizationStatus::kReservesNeeded: return "reserves_needed";
    case StaticOptimizationStatus::kIterationLimit: return "iteration_limit";
    case StaticOptimizationStatus::kBadInput: return "bad_input";
  }
  return "?";
}

StaticOptimizer::StaticOptimizer(int num_muscles, int num_actuated,
                                 const StaticOptimizationOptions& options)
    : nF_(num_muscles), na_(num_actuated), n_(num_muscles + num_actuated), opt_(options),
      As_(Eigen::MatrixXd::Zero(na_, n_)), N_(na_, na_), llt_(na_),
      b_(na_), x_(n_), y_(na_), zl_(nF_), zu_(nF_), F_(Eigen::VectorXd::Zero(nF_)),
      r_(Eigen::VectorXd::Zero(na_)), rd_(n_), rp_(na_), winv_(n_), g_(n_), rcl_(nF_), rcu_(nF_),
      dx_(n_), dy_(na_), dzl_(nF_), dzu_(nF_), dxa_(n_), dzla_(nF_), dzua_(nF_), tmp_(na_), wg_(n_), tmp_n_(n_), isl_(nF_), isu_(nF_),
      fixed_(nF_), rows_(na_, n_), nnz_(n_) {
  ColdStart();
}

void StaticOptimizer::ColdStart() {
  x_.head(nF_).setConstant(0.25);
  fixed_.setZero();
  x_.tail(na_).setZero();
  y_.setZero();
  zl_.setOnes();
  zu_.setOnes();
}

// out += s A x and out = Aᵀ y over the non-zeros of A.
void StaticOptimizer::AddAx(double s, const Eigen::VectorXd& x, Eigen::VectorXd* out) const {
  for (int i = 0; i < n_; ++i) {
    const double sx = s * x[i];
    for (int a = 0; a < nnz_[i]; ++a) (*out)[rows_(a, i)] += sx * As_(rows_(a, i), i);
  }
}
void StaticOptimizer::Aty(const Eigen::VectorXd& y, Eigen::VectorXd* out) const {
  for (int i = 0; i < n_; ++i) {
    double v = 0;
    for (int a = 0; a < nnz_[i]; ++a) v += As_(rows_(a, i), i) * y[rows_(a, i)];
    (*out)[i] = v;
  }
}

// N = A W⁻¹ Aᵀ from the columns' non-zeros (a muscle crosses few joints: about 4 of the 14
// actuated components), lower triangle, then its Cholesky factorization.
void StaticOptimizer::FactorNormalMatrix() {
  N_.setZero();
  for (int i = 0; i < n_; ++i) {
    const int* rows = &rows_(0, i);
    const int k = nnz_[i];
    const double w = winv_[i];
    for (int a = 0; a < k; ++a) {
      const double wa = w * As_(rows[a], i);
      for (int b = 0; b <= a; ++b) N_(rows[a], rows[b]) += wa * As_(rows[b], i);
    }
  }
  llt_.compute(N_);
}

// The Newton direction for complementarity right-hand sides rc_l = σμ − S_l Z_l e (− corrector)
// and rc_u alike, given the residuals rd_, rp_ and W⁻¹ in winv_ (see the header).
void StaticOptimizer::Direction(const Eigen::VectorXd& rc_l, const Eigen::VectorXd& rc_u) {
  g_ = -rd_;
  g_.head(nF_).array() += rc_l.array() * isl_.array() - rc_u.array() * isu_.array();
  // A W⁻¹ Aᵀ Δy = −r_p − A W⁻¹ g
  wg_ = winv_.cwiseProduct(g_);
  tmp_.noalias() = -rp_;
  AddAx(-1.0, wg_, &tmp_);
  dy_ = llt_.solve(tmp_);
  Aty(dy_, &dx_);
  dx_ = winv_.cwiseProduct(g_ + dx_);
  dzl_.array() = (rc_l.array() - zl_.array() * dx_.head(nF_).array()) * isl_.array();
  dzu_.array() = (rc_u.array() + zu_.array() * dx_.head(nF_).array()) * isu_.array();
}

// Largest α ≤ 1 keeping x in (0, 1) and z > 0 along the current direction.
double StaticOptimizer::StepToBoundary() const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const auto x = x_.head(nF_).array(), dx = dx_.head(nF_).array();
  const double to_lower = (dx < 0).select(-x / dx, kInf).minCoeff();
  const double to_upper = (dx > 0).select((1.0 - x) / dx, kInf).minCoeff();
  const double zl = (dzl_.array() < 0).select(-zl_.array() / dzl_.array(), kInf).minCoeff();
  const double zu = (dzu_.array() < 0).select(-zu_.array() / dzu_.array(), kInf).minCoeff();
  return std::min({1.0, to_lower, to_upper, zl, zu});
}

// The interior point leaves degenerate components (x_i and z_i both → 0) at about √μ. With the
// active set it has identified (a bound is active where its multiplier exceeds the distance to
// it), the equality-constrained problem on the free variables is solved exactly; the result
// replaces the iterate when it is primal and dual feasible, which makes the KKT residuals
// rounding-level.
bool StaticOptimizer::Polish() {
  for (int i = 0; i < nF_; ++i) fixed_[i] = zl_[i] > x_[i] ? -1 : zu_[i] > 1.0 - x_[i] ? 1 : 0;
  // Components near degeneracy may be misclassified: move the ones whose multiplier or value
  // comes out wrong and solve again (primal–dual active-set steps; one or two rounds at most in
  // practice).
  constexpr double kSlack = 1e-12;
  for (int round = 0; round < 8; ++round) {
    for (int i = 0; i < nF_; ++i) {
      winv_[i] = fixed_[i] ? 0.0 : 0.5;
      dx_[i] = fixed_[i] > 0 ? 1.0 : 0.0;
    }
    winv_.tail(na_).setConstant(0.5);
    dx_.tail(na_).setZero();
    FactorNormalMatrix();
    if (llt_.info() != Eigen::Success) return false;
    tmp_ = b_;
    AddAx(-1.0, dx_, &tmp_);
    dy_ = llt_.solve(tmp_);
    Aty(dy_, &g_);  // Aᵀy: 2x on the free set, 2x − z_l + z_u on the bounds
    bool consistent = true;
    for (int i = 0; i < nF_; ++i) {
      const int want = g_[i] < -kSlack ? -1 : g_[i] > 2.0 + kSlack ? 1 : 0;
      const bool ok = fixed_[i] < 0 ? g_[i] <= kSlack : fixed_[i] > 0 ? g_[i] >= 2.0 - kSlack : want == 0;
      if (!ok) fixed_[i] = want, consistent = false;
    }
    if (!consistent) continue;
    for (int i = 0; i < n_; ++i) {
      x_[i] = i < nF_ && fixed_[i] ? dx_[i] : (i < nF_ ? std::clamp(g_[i] / 2.0, 0.0, 1.0) : g_[i] / 2.0);
      if (i < nF_) {
        zl_[i] = fixed_[i] < 0 ? -g_[i] : 0.0;
        zu_[i] = fixed_[i] > 0 ? g_[i] - 2.0 : 0.0;
      }
    }
    y_ = dy_;
    return true;
  }
  return false;
}

StaticOptimizationStatus StaticOptimizer::Solve(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                                const Eigen::Ref<const Eigen::VectorXd>& f0,
                                                const Eigen::Ref<const Eigen::VectorXd>& T,
                                                bool warm) {
  iterations_ = 0;
  if (A.rows() != na_ || A.cols() != nF_ || f0.size() != nF_ || T.size() != na_ ||
      !A.allFinite() || !f0.allFinite() || !T.allFinite() || (f0.array() <= 0).any())
    return StaticOptimizationStatus::kBadInput;
  const double R0 = opt_.reserve_capacity;
  As_.leftCols(nF_) = A * f0.asDiagonal();
  As_.rightCols(na_).setIdentity();
  As_.rightCols(na_) *= R0;
  b_ = T;
  for (int i = 0; i < n_; ++i) {  // non-zero rows of each column, increasing
    nnz_[i] = 0;
    for (int r = 0; r < na_; ++r)
      if (As_(r, i) != 0) rows_(nnz_[i]++, i) = r;
  }
  const double tol_p = opt_.tolerance * (1.0 + b_.lpNorm<Eigen::Infinity>());
  StaticOptimizationStatus status = StaticOptimizationStatus::kIterationLimit;
  // The previous frame's active set, solved exactly for the new efforts (with active-set
  // corrections): between camera frames it rarely changes, and then no interior-point
  // iteration is needed.
  if (warm && has_solution_ && Polish()) {
    status = StaticOptimizationStatus::kConverged;
  } else if (warm && has_solution_) {
    // Back into the interior, centred at a small gap: the active set barely moves between
    // frames, so few iterations remain.
    constexpr double kMargin = 1e-3, kMu0 = 1e-4;
    x_.head(nF_) = x_.head(nF_).cwiseMax(kMargin).cwiseMin(1.0 - kMargin);
    zl_.array() = zl_.array().max(kMu0 / x_.head(nF_).array());
    zu_.array() = zu_.array().max(kMu0 / (1.0 - x_.head(nF_).array()));
  } else {
    ColdStart();
    // Reserves that meet the efforts at once: a primal-feasible start.
    tmp_ = b_;
    tmp_.noalias() -= As_.leftCols(nF_) * x_.head(nF_);
    x_.tail(na_) = tmp_ / R0;
  }
  for (; status != StaticOptimizationStatus::kConverged && iterations_ <= opt_.max_iterations;
       ++iterations_) {
    const auto s_l = x_.head(nF_).array();
    const auto s_u = 1.0 - x_.head(nF_).array();
    rd_.noalias() = 2.0 * x_;
    Aty(y_, &tmp_n_);
    rd_ -= tmp_n_;
    rd_.head(nF_) += zu_ - zl_;
    rp_ = -b_;
    AddAx(1.0, x_, &rp_);
    const double mu = ((s_l * zl_.array()).sum() + (s_u * zu_.array()).sum()) / (2.0 * nF_);
    // Relative to the solution's size: large reserves (overload) make the multipliers large.
    const double tol_d = opt_.tolerance * (1.0 + 2.0 * x_.lpNorm<Eigen::Infinity>());
    const double rp = rp_.lpNorm<Eigen::Infinity>(), rd = rd_.lpNorm<Eigen::Infinity>();
    // Close enough for the active set to show: polish; if that fails, iterate to full accuracy.
    const double loose = opt_.polish_tolerance / opt_.tolerance;
    if ((rp <= loose * tol_p && rd <= loose * tol_d && mu <= opt_.polish_tolerance && Polish()) ||
        (rp <= tol_p && rd <= tol_d && mu <= opt_.tolerance)) {
      status = StaticOptimizationStatus::kConverged;
      break;
    }
    if (iterations_ == opt_.max_iterations) break;
    isl_.array() = 1.0 / s_l;
    isu_.array() = 1.0 / s_u;
    winv_.head(nF_).array() = 1.0 / (2.0 + zl_.array() * isl_.array() + zu_.array() * isu_.array());
    winv_.tail(na_).setConstant(0.5);
    FactorNormalMatrix();
    // Predictor (affine scaling).
    rcl_.array() = -s_l * zl_.array();
    rcu_.array() = -s_u * zu_.array();
    Direction(rcl_, rcu_);
    double alpha = StepToBoundary();
    const double mu_aff = ((s_l + alpha * dx_.head(nF_).array()) * (zl_.array() + alpha * dzl_.array())).sum() +
                          ((s_u - alpha * dx_.head(nF_).array()) * (zu_.array() + alpha * dzu_.array())).sum();
    const double sigma = std::pow(mu_aff / (2.0 * nF_) / mu, 3);
    dxa_ = dx_, dzla_ = dzl_, dzua_ = dzu_;
    // Corrector: centring plus the second-order term of the complementarity (Δs_u = −Δx).
    rcl_.array() = sigma * mu - s_l * zl_.array() - dxa_.head(nF_).array() * dzla_.array();
    rcu_.array() = sigma * mu - s_u * zu_.array() + dxa_.head(nF_).array() * dzua_.array();
    Direction(rcl_, rcu_);
    alpha = std::min(1.0, 0.995 * StepToBoundary());
    x_ += alpha * dx_;
    y_ += alpha * dy_;
    zl_ += alpha * dzl_;
    zu_ += alpha * dzu_;
  }
  if (!x_.allFinite() || !y_.allFinite()) {
    ColdStart();
    has_solution_ = false;
    return StaticOptimizationStatus::kIterationLimit;
  }
  has_solution_ = status == StaticOptimizationStatus::kConverged;
  F_ = x_.head(nF_).cwiseProduct(f0);
  r_ = R0 * x_.tail(na_);
  if (status == StaticOptimizationStatus::kConverged &&
      r_.lpNorm<Eigen::Infinity>() > opt_.reserve_limit)
    status = StaticOptimizationStatus::kReservesNeeded;
  return status;
}

}  // namespace myolive::biomech
