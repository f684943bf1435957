// The EKF-D's process model (2025 paper, §2.2): the plant z̈ = M⁻¹ (Q₀ + Bᵀ T) with Ṫ = w̃, its
// linearization F (Eqs. 14–15), the state's integration over a step (Eqs. 23–26) and the
// discrete transition Φ and process noise Q_k (Eqs. 17–21). The filter (ekf_d.h) propagates its
// covariance through F's blocks and corrects; the two-thread schedule (ekf_d_schedule.h) runs
// parts of this model ahead of the caller.
//
// The plant's noise: σ_t (Table 2) is read as the standard deviation of T's increment over
// one step, so S = σ_t²/Δt (as σ_a is used in the EKF-K); the literal reading of Eq. 22,
// S = σ_t² Δt, is an option (kVarianceTimesStep).
#pragma once

#include <Eigen/Core>
#include <string>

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

// The discretized plant for a state x = [z; ż; T] of n = 2·n_z + n_T, sizes fixed at compile time
// or Eigen::Dynamic (see EkfDT). Allocates nothing after construction.
template <int NZ, int NT>
class EkfDProcessModel {
 public:
  static constexpr int D = Eigen::Dynamic;
  static constexpr int N = (NZ == D || NT == D) ? D : 2 * NZ + NT;
  static constexpr int NN = (NZ == D || NT == D) ? D : NT - NZ;  // D's null space
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;

  // Validates the options' noise (σ_t per effort, positive Δt, σ_a when shaped); throws
  // std::invalid_argument. Holds a reference to the plant.
  EkfDProcessModel(const DynamicPlant& plant, const EkfDOptions& options);

  void Linearize(const VecN& x);  // F at x (and z̈ there)
  void Transition();              // Q_k (and Φ for the exponential) from F
  void Integrate(VecN* x);        // x over one step, from the z̈ of the last Linearize
  // Φ of the last step: for the series (Eq. 17) formed here from F, the exponential as kept.
  MatN Phi() const;
  const MatN& F() const { return F_; }
  const MatN& Qk() const { return Qk_; }
  const MatN& ExponentialPhi() const { return Phi_; }  // after Transition, kExponential only
  const EkfDOptions& options() const { return opt_; }

 private:
  void ShapeEffortNoise();  // ST_ from dT_ (kAccelerations)

  const DynamicPlant& plant_;
  EkfDOptions opt_;
  int nz_, nT_, n_;
  Eigen::Matrix<double, NT, 1> S_, T_;  // S_: the noise's spectral density per effort
  double Sa_ = 0;                       // kAccelerations: the accelerations' density
  Eigen::Matrix<double, NT, NT> ST_;    // kAccelerations: the efforts' density matrix
  Eigen::Matrix<double, NT, NZ> Dp_;    // D⁺
  Eigen::Matrix<double, NT, NN> Z_, ZW_;   // D's null space: I − D⁺D = Z Zᵀ; Z Zᵀ diag(S) Z
  Eigen::Matrix<double, NN, NN> ZSZ_;      // Zᵀ diag(S) Z
  MatN F_, Phi_, Qk_;
  // Workspace.
  Eigen::Matrix<double, NZ, 1> zdd0_, zdd1_, zp_, zdp_, z1_, zd1_;
  Eigen::Matrix<double, NZ, NZ> dz_, dzd_;
  Eigen::Matrix<double, NZ, NT> dT_;
  Eigen::Matrix<double, NZ, NT> U_;  // ∂z̈/∂T times the efforts' density
};

}  // namespace myolive::biomech
