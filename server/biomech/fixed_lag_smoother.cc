#include "server/biomech/fixed_lag_smoother.h"

#include <stdexcept>

#include "server/biomech/small_dense.h"

namespace myolive::biomech {

FixedLagSmoother::FixedLagSmoother(int n, int lag, const EkfDOptions& o)
    : lag_(lag),
      dt_(o.dt),
      second_(o.transition == EkfDTransition::kSecondOrder),
      exponential_(o.transition == EkfDTransition::kExponential),
      slots_(static_cast<size_t>(lag + 1)),
      xs_(Eigen::VectorXd::Zero(n)),
      w_(n),
      v_(n),
      t_(n) {
  if (n < 1 || lag < 1 || lag > 100) throw std::invalid_argument("fixed-lag smoother: lag must be in [1, 100] frames");
  for (Slot& s : slots_) {
    s.x_f.setZero(n), s.x_p.setZero(n), s.P_f.setZero(n, n), s.F.setZero(n, n), s.L_p.setZero(n, n);
  }
}

void FixedLagSmoother::Predicted(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& P,
                                 const Eigen::Ref<const Eigen::MatrixXd>& F_or_Phi) {
  Slot& s = At(frames_);  // the frame the prediction is into
  s.x_p = x;
  s.F = F_or_Phi;
  s.L_p.triangularView<Eigen::Lower>() = P;
  s.factored = CholeskyInPlace(s.L_p);
  predicted_ = true;
}

void FixedLagSmoother::PhiTransposeTimes(const Slot& s, const Eigen::VectorXd& w, Eigen::VectorXd* out) {
  if (exponential_) {
    out->noalias() = s.F.transpose() * w;
    return;
  }
  t_.noalias() = s.F.transpose() * w;  // Φᵀ = I + Δt Fᵀ (+ Δt²/2 Fᵀ²)
  *out = w + dt_ * t_;
  if (second_) out->noalias() += (0.5 * dt_ * dt_) * (s.F.transpose() * t_);
}

bool FixedLagSmoother::Corrected(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& P) {
  if (frames_ > 0 && !predicted_) frames_ = 0;  // no prediction into this frame: a new stretch
  Slot& s = At(frames_);
  s.x_f = x;
  s.P_f = P;
  if (frames_ == 0) s.factored = false;
  predicted_ = false;
  ++frames_;
  ready_ = false;
  if (frames_ <= lag_) return true;
  const long newest = frames_ - 1;
  for (long j = newest; j > newest - lag_; --j)
    if (!At(j).factored) return false;
  xs_ = At(newest).x_f;
  for (long j = newest; j > newest - lag_; --j) {
    const Slot& cur = At(j);
    const Slot& prev = At(j - 1);
    w_ = xs_ - cur.x_p;  // P_p⁻¹ w = L⁻ᵀ L⁻¹ w
    cur.L_p.triangularView<Eigen::Lower>().solveInPlace(w_);
    cur.L_p.triangularView<Eigen::Lower>().transpose().solveInPlace(w_);
    PhiTransposeTimes(cur, w_, &v_);
    xs_ = prev.x_f;
    xs_.noalias() += prev.P_f * v_;
  }
  ready_ = true;
  return true;
}

}  // namespace myolive::biomech
