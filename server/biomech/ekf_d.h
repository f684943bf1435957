// EKF-D: the extended Kalman filter with the multibody dynamics inside (2025 paper, §2.2).
//
// State x = [z; ż; T] (n = 2·n_z + n_T): positions, velocities and the efforts T (joint torques,
// then the measured ground reactions last). Plant (Eq. 13): ż as the positions' rate,
// z̈ = M⁻¹ (Q₀ + Bᵀ T), and Ṫ = w̃, white noise of power spectral density S per effort.
// Linearised (Eqs. 14–15): F = [[0 I 0], [∂z̈/∂z ∂z̈/∂ż ∂z̈/∂T], [0 0 0]]; the simplified F keeps
// only ∂z̈/∂T. Prediction: the state integrated over Δt (forward Euler, Heun, implicit
// trapezoidal rule: Eqs. 23–26); P ← Φ P Φᵀ + Q_k with Φ = I + FΔt, I + FΔt + (FΔt)²/2 or
// exp(FΔt) (Eqs. 17–18), Q_k by the first-order formula (Eq. 19, all three terms) or by Van
// Loan's method (Eq. 21, which gives Φ = exp(FΔt) as well). Observations (Eq. 27): the markers
// m(z) and the measured efforts (force plates) directly.
//
// The pieces: the process model (ekf_d_process_model.h: plant, F, integration, Φ and Q_k), this
// filter (covariance propagation through F's blocks, the correction) and the two-thread
// schedule (ekf_d_schedule.h) that runs the next step's model ahead of the caller.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "server/biomech/ekf_d_process_model.h"
#include "server/biomech/ekf_d_schedule.h"

namespace myolive::biomech {

// Sizes known at compile time (the pendulum: EkfDT<4, 4, 3, 8>) make the small filter's
// products fixed-size; EkfD is the dynamic one. Unseen markers (NaN) are given no weight
// (their innovation zeroed, their variance 1e20 m²), so the sizes never change.
// Linear pseudo-measurements of the measured efforts T_r (T's last n_r): rows H T_r = y with
// variances var, the first `rows` of them used. A correction given them applies them first, one
// at a time at the predicted state (exact for independent rows), then the markers and plates.
struct EffortRows {
  EffortRows(int max_rows, int n_r)
      : H(Eigen::MatrixXd::Zero(max_rows, n_r)), y(Eigen::VectorXd::Zero(max_rows)), var(Eigen::VectorXd::Ones(max_rows)) {}
  Eigen::MatrixXd H;
  Eigen::VectorXd y, var;
  int rows = 0;
};

template <int NZ, int NT, int NR, int NM>
class EkfDT {
 public:
  using ProcessModel = EkfDProcessModel<NZ, NT>;
  static constexpr int D = Eigen::Dynamic;
  static constexpr int N = ProcessModel::N;
  static constexpr int N2 = NZ == D ? D : 2 * NZ;
  static constexpr int K = (NM == D || NR == D) ? D : NM + NR;
  using VecN = typename ProcessModel::VecN;
  using MatN = typename ProcessModel::MatN;

  EkfDT(const DynamicPlant& plant, const EkfDOptions& options);  // throws on sizes

  // x = [z, ż, T], P = diag(p0) (size n).
  using Vec = Eigen::Ref<const Eigen::VectorXd>;
  void Initialize(const Vec& z, const Vec& zd, const Vec& T, const Vec& p0);  // allocates nothing
  ~EkfDT();
  void Predict();
  // Markers y (num_marker_coordinates, NaN where unseen) and measured efforts r (n_r, NaN
  // where no plate measures).
  // Returns false (state untouched) when the innovation covariance is not positive definite.
  bool Correct(const Eigen::Ref<const Eigen::VectorXd>& y, const Eigen::Ref<const Eigen::VectorXd>& r);
  // The same in two steps, for a caller who has the markers before the prediction and the
  // efforts only after it (the plates are assigned to the feet at the predicted pose): the
  // markers' model and information are formed during the prediction (on the helper with two
  // threads). Correct(r) must follow Predict(y) (std::logic_error otherwise).
  void Predict(const Eigen::Ref<const Eigen::VectorXd>& y);
  bool Correct(const Eigen::Ref<const Eigen::VectorXd>& r);
  // The same with pseudo-measurements of the measured efforts applied first (EffortRows); false
  // (state untouched) also for a row without a positive variance.
  bool Correct(const Eigen::Ref<const Eigen::VectorXd>& r, const EffortRows& rows);

  auto z() const { return x_.head(nz_); }
  auto zd() const { return x_.segment(nz_, nz_); }
  auto T() const { return x_.tail(nT_); }
  const VecN& x() const { return x_; }
  const MatN& P() const { return P_; }
  const MatN& F() const { return model_.F(); }  // of the last prediction (two threads: until a correction)
  // What FixedLagSmoother::Predicted takes after a prediction: F, or Φ itself with the
  // exponential transition.
  const MatN& SmootherTransition() const {
    return opt_.transition == EkfDTransition::kExponential ? model_.ExponentialPhi() : model_.F();
  }
  // Φ of the last prediction: for the series (Eq. 17) formed from F — the prediction itself
  // propagates P through F's blocks (PropagateCovariance) without forming Φ.
  MatN Phi() const { return model_.Phi(); }
  const MatN& Qk() const { return model_.Qk(); }
  const EkfDOptions& options() const { return opt_; }

 private:
  void PropagateCovariance();  // P_ ← Φ P_ Φᵀ for the series Φ, from F's blocks
  void PredictWith(const Eigen::Ref<const Eigen::VectorXd>* y);
  // The schedule's task (two threads, the series Φ), launched by a correction (or the
  // prediction): the model's Linearize and Transition at the estimate, then, when the prediction
  // opens the gate (y_next_ set and, with the simplified F, x_ integrated), AfterTheGate.
  EkfDSchedule::Task Ahead();
  void AfterTheGate();  // the full F's Integrate; PrepareMarkers(*y_next_) if y_next_ is set
  // m(z) and ∂m/∂z at the predicted z, the markers' innovations and weights and (dynamic sizes)
  // their information G_z's factor and b's z part.
  void PrepareMarkers(const Eigen::Ref<const Eigen::VectorXd>& y);
  bool Update(const Eigen::Ref<const Eigen::VectorXd>& r);  // the correction after PrepareMarkers
  // EffortRows one at a time, then the markers' innovations (and information vector) moved to
  // the updated z; false (nothing applied) if a row's variance is not positive.
  bool ApplyEffortRows(const EffortRows& rows);
  bool CorrectInInformationForm();  // the dynamic filter's update; false: G not positive definite

  const DynamicPlant& plant_;
  ProcessModel model_;
  const EkfDOptions& opt_;  // the model's (Van Loan's noise implies the exponential Φ)
  int nz_, nT_, nr_, nm_, n_, k_;
  VecN x_;
  MatN P_;
  // Workspace.
  Eigen::Matrix<double, NM, 1> m_;
  Eigen::Matrix<double, NM, NZ> J_;
  Eigen::Matrix<double, NZ, N> G_;    // F_ż P
  Eigen::Matrix<double, N2, N> X_;    // (Φ − I) P, its z and ż rows
  Eigen::Matrix<double, NZ, NZ> H_;   // F_ż P F_żᵀ
  Eigen::Matrix<double, N2, NZ> K_;   // X F_żᵀ
  Eigen::Matrix<double, N2, NZ> XE_;  // X (Φ − I)ᵀ: its z columns, …
  Eigen::Matrix<double, NZ, NZ> XEd_; // … and its ż rows' ż columns
  Eigen::Matrix<double, N, K> PHt_;
  Eigen::Matrix<double, K, N> Kt_;
  Eigen::Matrix<double, K, K> S_k_;
  Eigen::Matrix<double, K, 1> nu_, R_;
  Eigen::LLT<Eigen::Matrix<double, K, K>> llt_;
  VecN x_prior_;  // the small filter's sequential update
  VecN ph_;       // P hᵀ of an effort row
  Eigen::Matrix<double, NZ, 1> dz_;
  MatN P_prior_;
  // The dynamic filter's information-form update (CorrectInInformationForm).
  Eigen::MatrixXd Gz_, Lo_, Poo_, Mo_, Ro_, Vo_, Jw_;  // Gz_, Mo_: factored in place
  Eigen::VectorXd bo_, do_, wo_, wnu_;
  EkfDSchedule schedule_;  // threads = 2
  const Eigen::Ref<const Eigen::VectorXd>* y_next_ = nullptr;  // during Predict(y)
  bool prepared_ = false;  // PrepareMarkers ran for this prediction
  bool gz_ok_ = false;     // G_z positive definite
};

using EkfD = EkfDT<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>;

}  // namespace myolive::biomech
