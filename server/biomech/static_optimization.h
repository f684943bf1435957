// Muscle forces by static optimization (2023 paper, section 2.4, Eqs. 22–24):
//
//   min Σ (F_i/F⁰_i)² + Σ (r_j/R⁰)²   s.t.  A F + r = T_a,   0 ≤ F_i ≤ F⁰_i,
//
// where A = J_aᵀ holds the moment arms of the n_a actuated effort components T_a and r are the
// reserve actuators, one per actuated component, unbounded but penalised by their small capacity
// R⁰ (so the problem is always feasible and strictly convex).
//
// Solver: Mehrotra's predictor–corrector interior-point method specialised to this problem. In
// the scaled variables x = [F/F⁰; r/R⁰] the Hessian is 2I and only the muscles have (box)
// bounds, so each Newton step reduces to one n_a × n_a normal-equation system A W⁻¹ Aᵀ (W
// diagonal), factorised once per iteration and solved twice (predictor, corrector); a final
// polishing step solves the problem exactly on the active set the iterations identified. Warm
// starts from the previous frame's solution pulled back into the interior. Never throws, never
// allocates after construction.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace myolive::biomech {

struct StaticOptimizationOptions {
  double reserve_capacity = 1.0;  // R⁰, N·m
  // Status kReservesNeeded when a reserve supplies more than this (N·m): the muscles alone
  // cannot (comfortably) produce T_a.
  double reserve_limit = 1.0;
  double tolerance = 1e-10;  // on the scaled KKT residuals and the complementarity gap
  // From this gap on, the active set is tried (polishing): exact when it is right, otherwise
  // the iterations go on to `tolerance`.
  double polish_tolerance = 1e-3;
  int max_iterations = 60;
};

enum class StaticOptimizationStatus { kConverged, kReservesNeeded, kIterationLimit, kBadInput };
const char* ToString(StaticOptimizationStatus s);

class StaticOptimizer {
 public:
  StaticOptimizer(int num_muscles, int num_actuated, const StaticOptimizationOptions& options = {});

  // A: n_a × n_F moment arms (m) of the actuated components, f0: n_F maximum isometric forces
  // (N, positive), T: n_a efforts (N·m). warm: start from the previous solution.
  StaticOptimizationStatus Solve(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::VectorXd>& f0,
                                 const Eigen::Ref<const Eigen::VectorXd>& T, bool warm = true);

  const Eigen::VectorXd& forces() const { return F_; }      // N
  const Eigen::VectorXd& reserves() const { return r_; }    // N·m
  int iterations() const { return iterations_; }
  // The scaled solution and its multipliers, for KKT checks: x = [F/F⁰; r/R⁰], y (equalities),
  // z_lower / z_upper (the muscles' bounds 0 ≤ x_i ≤ 1), and the scaled constraint matrix.
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& y() const { return y_; }
  const Eigen::VectorXd& z_lower() const { return zl_; }
  const Eigen::VectorXd& z_upper() const { return zu_; }
  const Eigen::MatrixXd& scaled_A() const { return As_; }

 private:
  void ColdStart();
  bool Polish();
  void FactorNormalMatrix();
  void AddAx(double s, const Eigen::VectorXd& x, Eigen::VectorXd* out) const;
  void Aty(const Eigen::VectorXd& y, Eigen::VectorXd* out) const;
  void Direction(const Eigen::VectorXd& rc_l, const Eigen::VectorXd& rc_u);
  double StepToBoundary() const;

  int nF_, na_, n_;
  StaticOptimizationOptions opt_;
  bool has_solution_ = false;
  int iterations_ = 0;
  Eigen::MatrixXd As_, N_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd b_, x_, y_, zl_, zu_, F_, r_;
  // Per iteration: residuals, W⁻¹, right-hand sides, directions.
  Eigen::VectorXd rd_, rp_, winv_, g_, rcl_, rcu_, dx_, dy_, dzl_, dzu_, dxa_, dzla_, dzua_, tmp_, wg_, tmp_n_;
  Eigen::VectorXd isl_, isu_;  // 1/x and 1/(1 − x) of the muscles, per iteration
  Eigen::VectorXi fixed_;  // polishing: −1 at the lower bound, +1 at the upper, 0 free
  Eigen::MatrixXi rows_;   // per column of As_: its non-zero rows (first nnz_[i])
  Eigen::VectorXi nnz_;
};

}  // namespace myolive::biomech
