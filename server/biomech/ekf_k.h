// EKF-K: the kinematic extended Kalman filter of the 2023 paper (§2.2.1, Eqs. 1–3) and the
// 2025 paper (§2.1): per coordinate a third-order discrete Wiener-process-acceleration model,
// markers as sensors.
//
// State x = [z; ż; z̈] (3·n_z; positions, then velocities, then accelerations), or [z; ż] for
// the second-order variant. Φ is the same
// 3×3 block for every coordinate, H = [∂m/∂z 0 0]. The correction uses the information form on
// the position block (Woodbury): with G = Hᵀ R⁻¹ H and b = Hᵀ R⁻¹ ν (plus weak priors that
// hold the rotations near plausible values, so that coordinates the visible markers cannot
// determine never diverge and G stays positive definite),
//   A = P_zz + G⁻¹,   x ← x + P_{·z} A⁻¹ G⁻¹ b,   P ← P − P_{·z} A⁻¹ P_{z·},
// computed without G⁻¹ as A⁻¹ = L (I + Lᵀ P_zz L)⁻¹ Lᵀ with G = L Lᵀ: two n_z × n_z Cholesky
// factorizations, one dense (3·n_z × n_z)·(n_z × n_z) product and a symmetric rank-n_z update
// instead of a (3·n_markers)² factorization.
// Markers that are NaN are left out. No allocation per frame.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

struct EkfKOptions {
  int order = 3;            // 3: [z, ż, z̈] (EKF-K); 2: [z, ż] (the offline reference of §3.2)
  double sigma_m2 = 1e-4;   // marker noise variance, m² (the paper's tuned value)
  double sigma_w2 = 625;    // acceleration-increment variance per step, (m/s²)² or (rad/s²)²
  Eigen::VectorXd sigma_w2_per_dof;  // optional override, size n_z
  double prior_sigma2 = 10;          // weak prior on absolute angles: z_j ~ N(0, σ²), rad²
  // Prior on the relative joints' coordinates (toes, neck; one marker or none each): their
  // range is small, and without it a swapped marker could be "explained" by a toe flexed 140°.
  double prior_sigma2_relative = 0.25;
  // Prior on γ_child − γ_parent of spherical joints (≈ the axial rotation of a near-vertical
  // segment; σ² 0.15 rad², 22°): the axial rotations are the least observed coordinates (two
  // markers a few centimetres either side of the bone), and a 180° flip would otherwise explain
  // a swap of such a pair. (A twist about the child's own long axis was tried: no fewer swaps,
  // larger errors.)
  double prior_sigma2_axial = 0.15;
  // The same on α and β of a spherical joint whose body carries fewer than two markers (a foot
  // with a toe marker only, a hand, an unmarked trunk): its rotation about the line from its
  // joint centre to its one marker is not observed and would drift.
  double prior_sigma2_undetermined = 0.15;
  double p0_position = 1e-4, p0_velocity = 1.0, p0_acceleration = 100.0;  // initial variances
};

enum class CorrectStatus { kUpdated, kNoMarkers, kNumericalFailure };

class EkfK {
 public:
  EkfK(const Model& model, const EkfKOptions& options);

  // z0 with zero velocities and accelerations, P = diag(p0_*).
  void Initialize(const Eigen::Ref<const Eigen::VectorXd>& z0);
  // x ← Φ x, P ← Φ P Φᵀ + Q for a step of dt seconds (the actual camera interval).
  void Predict(double dt);
  // Correction with measured markers y (3·n_m, NaN for lost markers), given kin evaluated at
  // the predicted state (CalcObservation(model, z(), kin)). Leaves the state unchanged on
  // failure.
  CorrectStatus Correct(const Model& model, const KinematicsWorkspace& kin,
                        const Eigen::Ref<const Eigen::VectorXd>& y);

  auto z() const { return x_.head(n_); }
  auto zd() const { return x_.segment(n_, n_); }
  auto zdd() const { return x_.segment(order_ == 3 ? 2 * n_ : n_, n_); }  // order 3 only
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::MatrixXd& P() const { return P_; }
  int num_dofs() const { return n_; }
  // Normalized innovation squared of the last correction, per visible coordinate (≈ 1 when the
  // noise model fits), and how many markers it used.
  double last_nis() const { return last_nis_; }
  int last_markers_used() const { return last_used_; }
  // Multiply–adds of one correction with every marker visible (for the benchmark's report).
  double CorrectionMultiplyAdds(int markers) const;

 private:
  int n_, nm_, order_;
  EkfKOptions opt_;
  Eigen::VectorXd x_, q_;  // q_: per-dof σ_w²
  Eigen::MatrixXd P_;
  std::vector<double> prior_w_;   // 1/σ² of the prior on each coordinate (0: none)
  // Pseudo-measurements z_child − z_parent ~ N(0, 1/w): (child dof, parent dof, w).
  struct RelativePrior { int child, parent; double w; };
  std::vector<RelativePrior> relative_;
  std::vector<double> marker_w_;  // 1/σ² per marker
  // Workspace.
  Eigen::MatrixXd Hv_, G_, A_, T_, R_, V_;
  Eigen::VectorXd b_, v_, dx_;
  double last_nis_ = 0;
  int last_used_ = 0;
};

}  // namespace myolive::biomech
