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
// The plant's noise: σ_t (Table 2) is read as the standard deviation of T's increment over
// one step, so S = σ_t²/Δt (as σ_a is used in the EKF-K); the literal reading of Eq. 22,
// S = σ_t² Δt, is an option (kVarianceTimesStep).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "server/biomech/fork_join.h"

namespace myolive::biomech {

// A multibody system for the EKF-D: z̈ = M⁻¹ (Q₀ + Bᵀ T), markers m(z). Outputs are sized by
// the caller.
class DynamicPlant {
 public:
  using In = Eigen::Ref<const Eigen::VectorXd>;
  virtual ~DynamicPlant() = default;
  virtual int num_coordinates() const = 0;         // n_z
  virtual int num_efforts() const = 0;             // n_T
  virtual int num_measured_efforts() const = 0;    // the last n_r of T (force plates)
  virtual int num_marker_coordinates() const = 0;  // length of m(z)
  virtual void Accelerations(In z, In zd, In T, Eigen::Ref<Eigen::VectorXd> zdd) const = 0;
  // z̈ with ∂z̈/∂T (n_z × n_T) and, if `full`, ∂z̈/∂z and ∂z̈/∂ż (n_z × n_z; else untouched).
  virtual void Jacobians(In z, In zd, In T, bool full, Eigen::Ref<Eigen::VectorXd> zdd,
                         Eigen::Ref<Eigen::MatrixXd> dz, Eigen::Ref<Eigen::MatrixXd> dzd,
                         Eigen::Ref<Eigen::MatrixXd> dT) const = 0;
  // m(z) and ∂m/∂z.
  virtual void Markers(In z, Eigen::Ref<Eigen::VectorXd> m, Eigen::Ref<Eigen::MatrixXd> J) const = 0;
  // For the acceleration-shaped effort noise: D⁺ = Dᵀ(DDᵀ)⁻¹ (n_T × n_z) and Z (n_T × (n_T − n_z)),
  // an orthonormal basis of D's null space (I − D⁺D = Z Zᵀ), for D = ∂z̈/∂T (full row rank), the
  // dT of the last Jacobians call. This default: a Householder QR of Dᵀ (D Dᵀ would square D's
  // condition number); a plant that knows D's factors may do better. With EkfDOptions.threads = 2
  // the filter calls it while another thread calls Accelerations: a plant must allow that (no
  // other calls overlap).
  virtual void EffortPseudoInverse(const Eigen::Ref<const Eigen::MatrixXd>& dT, Eigen::Ref<Eigen::MatrixXd> Dp,
                                   Eigen::Ref<Eigen::MatrixXd> Z) const;
};

enum class EkfDIntegrator { kForwardEuler, kHeun, kTrapezoidal };
enum class EkfDTransition { kFirstOrder, kSecondOrder, kExponential };
enum class EkfDProcessNoise { kFirstOrder, kVanLoan };
enum class EkfDLinearization { kFull, kSimplified };
enum class EkfDNoiseDensity { kVariancePerStep, kVarianceTimesStep };
// The efforts' random walk: independent per effort (σ_t, the paper), or shaped by the plant
// (kAccelerations): the efforts' increments are those that change the generalized
// accelerations by white noise of σ_a per coordinate — S_T = D⁺ S_a D⁺ᵀ with D = ∂z̈/∂T at
// the current state and D⁺ = Dᵀ(DDᵀ)⁻¹ — plus σ_t projected onto D's null space (what moves
// no coordinate: how the feet share a load, seen only by the plates), N S_t Nᵀ with
// N = I − D⁺D. A light segment (toe, hand) then gets the torque noise that its inertia can take
// instead of the heavy segments' σ_t, and an ankle torque moves with the ground moment it
// balances.
enum class EkfDEffortNoise { kPerEffort, kAccelerations };

struct EkfDOptions {
  EkfDIntegrator integrator = EkfDIntegrator::kHeun;
  EkfDTransition transition = EkfDTransition::kSecondOrder;  // kVanLoan implies kExponential
  EkfDProcessNoise process_noise = EkfDProcessNoise::kFirstOrder;
  EkfDLinearization linearization = EkfDLinearization::kSimplified;
  EkfDNoiseDensity density = EkfDNoiseDensity::kVariancePerStep;
  EkfDEffortNoise effort_noise = EkfDEffortNoise::kPerEffort;
  double sigma_a = 100;         // rad/s² or m/s², per coordinate (kAccelerations)
  double dt = 0.01;             // s
  Eigen::VectorXd sigma_t;      // per effort (N or N·m), n_T
  double sigma_marker = 0.01;   // m
  Eigen::VectorXd sigma_plate;  // per measured effort, n_r
  int trapezoid_max_iterations = 50;
  double trapezoid_tolerance = 1e-12;  // on ż, absolute
  // 2: the dynamic filter on two threads (ForkJoin), for the series Φ. Once a correction has
  // the estimate, a helper linearizes there and builds Q_k while the caller updates P; in the
  // prediction the caller propagates P (with the simplified F, after integrating the state)
  // while the helper (with the full F) integrates and, after Predict(y), forms the markers'
  // model and information. The same operations, so the same results to the bit. Between a
  // correction and the next prediction the helper works on F() and Qk() and the plant (the
  // caller must not use the plant then) and spins, then sleeps: for back-to-back frames (process,
  // reprocessing), not a live camera's.
  int threads = 1;
};

// Parses "euler|heun|trapezoidal", "1|2|exp", "1|vanloan", "full|simplified"; throws
// std::invalid_argument naming the choices.
EkfDIntegrator ParseEkfDIntegrator(const std::string& s);
EkfDTransition ParseEkfDTransition(const std::string& s);
EkfDProcessNoise ParseEkfDProcessNoise(const std::string& s);
EkfDLinearization ParseEkfDLinearization(const std::string& s);
std::string ToString(EkfDIntegrator v);
std::string ToString(EkfDTransition v);
std::string ToString(EkfDProcessNoise v);
std::string ToString(EkfDLinearization v);

// Sizes known at compile time (the pendulum: EkfDT<4, 4, 3, 8>) make the small filter's
// products fixed-size; EkfD is the dynamic one. Unseen markers (NaN) are given no weight
// (their innovation zeroed, their variance 1e20 m²), so the sizes never change.
template <int NZ, int NT, int NR, int NM>
class EkfDT {
 public:
  static constexpr int D = Eigen::Dynamic;
  static constexpr int N = (NZ == D || NT == D) ? D : 2 * NZ + NT;
  static constexpr int N2 = NZ == D ? D : 2 * NZ;
  static constexpr int K = (NM == D || NR == D) ? D : NM + NR;
  static constexpr int NN = (NZ == D || NT == D) ? D : NT - NZ;  // D's null space
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;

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

  auto z() const { return x_.head(nz_); }
  auto zd() const { return x_.segment(nz_, nz_); }
  auto T() const { return x_.tail(nT_); }
  const VecN& x() const { return x_; }
  const MatN& P() const { return P_; }
  const MatN& F() const { return F_; }  // of the last prediction (two threads: until a correction)
  // Φ of the last prediction: for the series (Eq. 17) formed here from F — the prediction
  // itself propagates P through F's blocks (PropagateCovariance) without forming Φ.
  MatN Phi() const;
  const MatN& Qk() const { return Qk_; }
  const EkfDOptions& options() const { return opt_; }

 private:
  void Linearize();   // F_ at x_ (and z̈ there)
  void ShapeEffortNoise();  // ST_ from dT_ (kAccelerations)
  void Transition();  // Qk_ (and Phi_ for the exponential) from F_
  void PropagateCovariance();  // P_ ← Φ P_ Φᵀ for the series Φ, from F's blocks
  void Integrate();   // x_ over one step
  void PredictWith(const Eigen::Ref<const Eigen::VectorXd>* y);
  // Threads = 2, the series Φ: the helper's task, launched by a correction (or the prediction):
  // Linearize and Transition at the estimate, then, when the prediction opens the gate (y_next_
  // set and, with the simplified F, x_ integrated), AfterTheGate; nothing more if cancelled.
  static void Ahead(void* self);
  void AfterTheGate();  // the full F's Integrate; PrepareMarkers(*y_next_) if y_next_ is set
  void LaunchAhead();
  void OpenTheGate(int gate);
  void CancelAhead();  // before x_ changes other than by the prediction (Initialize, Correct(y, r))
  // m(z) and ∂m/∂z at the predicted z, the markers' innovations and weights and (dynamic sizes)
  // their information G_z's factor and b's z part.
  void PrepareMarkers(const Eigen::Ref<const Eigen::VectorXd>& y);
  bool Update(const Eigen::Ref<const Eigen::VectorXd>& r);  // the correction after PrepareMarkers
  bool CorrectInInformationForm();  // the dynamic filter's update; false: G not positive definite

  const DynamicPlant& plant_;
  EkfDOptions opt_;
  int nz_, nT_, nr_, nm_, n_, k_;
  VecN x_;
  Eigen::Matrix<double, NT, 1> S_, T_;  // S_: the noise's spectral density per effort
  double Sa_ = 0;                       // kAccelerations: the accelerations' density
  Eigen::Matrix<double, NT, NT> ST_;    // kAccelerations: the efforts' density matrix
  Eigen::Matrix<double, NT, NZ> Dp_;    // D⁺
  Eigen::Matrix<double, NT, NN> Z_, ZW_;   // D's null space: I − D⁺D = Z Zᵀ; Z Zᵀ diag(S) Z
  Eigen::Matrix<double, NN, NN> ZSZ_;      // Zᵀ diag(S) Z
  MatN P_, F_, Phi_, Qk_;
  // Workspace.
  Eigen::Matrix<double, NZ, 1> zdd0_, zdd1_, zp_, zdp_, z1_, zd1_;
  Eigen::Matrix<double, NZ, NZ> dz_, dzd_;
  Eigen::Matrix<double, NZ, NT> dT_;
  Eigen::Matrix<double, NM, 1> m_;
  Eigen::Matrix<double, NM, NZ> J_;
  Eigen::Matrix<double, NZ, N> G_;    // F_ż P
  Eigen::Matrix<double, N2, N> X_;    // (Φ − I) P, its z and ż rows
  Eigen::Matrix<double, NZ, NZ> H_;   // F_ż P F_żᵀ
  Eigen::Matrix<double, N2, NZ> K_;   // X F_żᵀ
  Eigen::Matrix<double, N2, NZ> XE_;  // X (Φ − I)ᵀ: its z columns, …
  Eigen::Matrix<double, NZ, NZ> XEd_; // … and its ż rows' ż columns
  Eigen::Matrix<double, NZ, NT> U_;   // ∂z̈/∂T times the efforts' density
  Eigen::Matrix<double, N, K> PHt_;
  Eigen::Matrix<double, K, N> Kt_;
  Eigen::Matrix<double, K, K> S_k_;
  Eigen::Matrix<double, K, 1> nu_, R_;
  Eigen::LLT<Eigen::Matrix<double, K, K>> llt_;
  VecN x_prior_;  // the small filter's sequential update
  MatN P_prior_;
  // The dynamic filter's information-form update (CorrectInInformationForm).
  Eigen::MatrixXd Gz_, Lo_, Poo_, Mo_, Ro_, Vo_, Jw_;  // Gz_, Mo_: factored in place
  Eigen::VectorXd bo_, do_, wo_, wnu_;
  std::unique_ptr<ForkJoin> helper_;  // threads = 2
  static constexpr int kGateClosed = 0, kGateOpen = 1, kGateCancelled = 2;
  bool ahead_ = false;                   // Ahead is on the helper
  std::atomic<bool> linearized_{false};  // Ahead has linearized
  std::atomic<int> gate_{kGateClosed};
  const Eigen::Ref<const Eigen::VectorXd>* y_next_ = nullptr;  // during Predict(y)
  bool prepared_ = false;  // PrepareMarkers ran for this prediction
  bool gz_ok_ = false;     // G_z positive definite
};

using EkfD = EkfDT<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>;

}  // namespace myolive::biomech
