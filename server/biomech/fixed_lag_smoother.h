// A fixed-lag smoother for the EKF-D (Rauch–Tung–Striebel over the last `lag` frames): each
// frame, the state `lag` frames back estimated from the markers and plates up to the newest
// frame — the EKF-D's efforts without their delay (≈ 13 ms: its random-walk efforts follow the
// data), at a latency of `lag` frames. Backward from the newest filtered state x_N:
//   x_s(j−1) = x_f(j−1) + P_f(j−1) Φ_jᵀ P_p(j)⁻¹ (x_s(j) − x_p(j)),  j = N … N − lag + 1,
// with x_p(j), P_p(j) the prediction into frame j and Φ_j its transition (the series
// I + FΔt (+ (FΔt)²/2) from F, or the exponential given as it is). Only the state is smoothed
// (no covariances): one Cholesky factor of P_p per frame (small_dense.h), then matrix–vector
// products.
// Allocates nothing after construction.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "server/biomech/ekf_d_process_model.h"

namespace myolive::biomech {

class FixedLagSmoother {
 public:
  // n states, lag ≥ 1 frames, the filter's options (Δt and Φ's form). Throws std::invalid_argument.
  FixedLagSmoother(int n, int lag, const EkfDOptions& options);
  void Reset() { frames_ = 0; }  // a new stretch: the next Corrected is its first frame
  // After a prediction into the next frame: the predicted state and covariance and the filter's
  // F (or Φ itself with the exponential transition).
  void Predicted(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& P,
                 const Eigen::Ref<const Eigen::MatrixXd>& F_or_Phi);
  // After the frame's correction (the first frame of a stretch: after Initialize): the filtered
  // state and covariance. Runs the backward pass once `lag` frames are stored; false when the
  // predicted covariance is not positive definite (then not ready until `lag` more frames).
  bool Corrected(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& P);
  bool ready() const { return ready_; }
  // The state `lag` frames before the last corrected frame, smoothed (after a true Corrected).
  const Eigen::VectorXd& smoothed() const { return xs_; }
  int lag() const { return lag_; }

 private:
  struct Slot {
    Eigen::VectorXd x_f, x_p;
    Eigen::MatrixXd P_f, F;
    Eigen::MatrixXd L_p;  // the prediction's covariance's Cholesky factor (lower)
    bool factored = false;
  };
  Slot& At(long frame) { return slots_[static_cast<size_t>(frame % static_cast<long>(slots_.size()))]; }
  void PhiTransposeTimes(const Slot& s, const Eigen::VectorXd& w, Eigen::VectorXd* out);

  int lag_;
  double dt_;
  bool second_, exponential_;
  std::vector<Slot> slots_;
  long frames_ = 0;  // corrected frames in this stretch
  bool predicted_ = false, ready_ = false;
  Eigen::VectorXd xs_, w_, v_, t_;
};

}  // namespace myolive::biomech
