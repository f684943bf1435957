// The full body as an EKF-D plant (2025 paper §2.2.1): z̈ = M⁻¹ (Q₀ + Bᵀ T) with the paper's
// explicit terms (dynamics.h, CalcEquationsOfMotion). Efforts T: the joint efforts (the n_z − 6
// non-root components of the inverse dynamics' T, same layout), then per foot (model.feet) the
// ground's force and its moment about the ankle's joint centre (the foot's origin), world axes.
// Where the force acts matters for the filter, which holds the efforts between frames: at a
// point fixed in the lab the light foot is an inverted pendulum on it (growing at ~200 s⁻¹,
// far faster than a camera frame); at the foot's centre of gravity, 3 cm below the ankle, the
// upward force still tips the foot over, at ~√(F·d/I) ≈ 70–230 s⁻¹ (measured: the foot's axial
// angle grew tenfold per 10-ms step); through the ankle it exerts no moment about the joint
// the foot turns on. A plate's reading maps to them through the foot's position:
// ReactionMoment. Markers: the model's.
//
// Linearization: ∂z̈/∂T exactly (M⁻¹ times the efforts' generalized-force columns); the full
// F_k's ∂z̈/∂z and ∂z̈/∂ż = −M⁻¹ Bᵀ ∂T_ID/∂(z, ż) with the inverse dynamics' exact derivatives
// (InverseDynamicsDerivatives: automatic differentiation of the recursion).
// Not thread-safe (workspaces inside), except that EffortPseudoInverse may run beside
// Accelerations or Markers (their workspaces are apart), as the EKF-D's two threads need.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/equations_of_motion.h"
#include "server/biomech/inverse_dynamics_derivatives.h"
#include "server/biomech/ekf_d.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

// The EKF-K's plausibility priors (ekf_k.h) as pseudo-markers: rows w·(z_a − z_b) appended
// to m(z), measured as 0, with w = σ_marker/σ so that the filter's marker variance σ_marker²
// makes them N(0, σ²). σ² = 0 leaves a kind out.
struct FullBodyPriors {
  double sigma_marker = 0.02;    // m, the filter's
  double sigma2 = 0;             // every rotation
  double sigma2_relative = 0;    // joints without absolute orientation (toes, neck)
  double sigma2_axial = 0;       // γ_child − γ_parent of spherical joints
  double sigma2_foot_roll = 0;   // α_foot − α_shank: the foot's roll on the shank (ankle
                                 // inversion–eversion), model.feet under spherical joints
  // The feet's contact points (heel and ball, FootContactPoints) as pseudo-markers, σ in m: a
  // point on the ground is measured where the last estimate had it (GroundSupport::ContactRows).
  // 0: none.
  double sigma_contact = 0;
  // What the full body needs with the paper's skin artefact (README, EKF-D): the EKF-K's
  // priors, the axial one tighter (0.005 rad², was 0.15), the feet's roll at 0.01.
  static FullBodyPriors Recommended() { return {0.02, 10, 0.25, 0.005, 0.01}; }
};

// The options the full body needs to stay on track, with Table 4's σ_s = 20 mm: the full F and
// the efforts' noise shaped by the accelerations (σ_a 100, Table 4's σ_t in the null space).
EkfDOptions FullBodyEkfDChoices();
// Those with Table 4's EKF-D noise for a full-body model at `rate` (σ_τ 50 N·m for the joint
// efforts and the feet's moments, σ_f 1 kN for the feet's forces, σ_p 40).
EkfDOptions FullBodyEkfDOptions(const Model& model, double rate);

class FullBodyPlant : public DynamicPlant {
 public:
  explicit FullBodyPlant(const Model& model, const FullBodyPriors& priors = {});  // holds a reference

  int num_coordinates() const override { return nz_; }
  int num_efforts() const override { return nj_ + 6 * nf_; }
  int num_measured_efforts() const override { return 6 * nf_; }
  int num_marker_coordinates() const override {
    return 3 * model_.num_markers() + num_prior_rows() + num_contact_rows();
  }
  int num_prior_rows() const { return static_cast<int>(priors_.size()); }  // after the markers
  // m(z)'s last rows: per foot (model.feet order) its heel's and its ball's position, times
  // contact_weight() (= σ_marker / σ_contact); none without sigma_contact.
  static constexpr int kContactPoints = 2;  // heel, ball
  int num_contact_rows() const { return contact_weight_ > 0 ? 3 * kContactPoints * nf_ : 0; }
  int contact_row(int foot, int point) const {
    return 3 * model_.num_markers() + num_prior_rows() + 3 * (kContactPoints * foot + point);
  }
  double contact_weight() const { return contact_weight_; }
  // A contact point in its foot's frame (point 0 the heel, 1 the ball: FootContactPoints).
  Eigen::Vector3d ContactPoint(int foot, int point) const;
  void Accelerations(In z, In zd, In T, Eigen::Ref<Eigen::VectorXd> zdd) const override;
  void Jacobians(In z, In zd, In T, bool full, Eigen::Ref<Eigen::VectorXd> zdd,
                 Eigen::Ref<Eigen::MatrixXd> dz, Eigen::Ref<Eigen::MatrixXd> dzd,
                 Eigen::Ref<Eigen::MatrixXd> dT) const override;
  void Markers(In z, Eigen::Ref<Eigen::VectorXd> m, Eigen::Ref<Eigen::MatrixXd> J) const override;
  // D = M⁻¹C (C: the efforts' generalized forces) ⇒ D⁺ = Cᵀ(CCᵀ)⁻¹M = C⁺M (M symmetric) and
  // D's null space is C's (I − C⁺C): C (unit joint efforts, the feet's levers) is well
  // conditioned where M⁻¹ (toes to trunk) is not, so CCᵀ's Cholesky replaces the QR. At the
  // last Jacobians' state.
  void EffortPseudoInverse(const Eigen::Ref<const Eigen::MatrixXd>& dT, Eigen::Ref<Eigen::MatrixXd> Dp,
                           Eigen::Ref<Eigen::MatrixXd> Z) const override;

  // A foot's ground moment about its ankle at z from the force F and the moment n_O about the
  // lab's origin (world axes).
  Eigen::Vector3d ReactionMoment(In z, int foot, const Eigen::Vector3d& F, const Eigen::Vector3d& n_O) const;
  // The feet's external wrenches (moments about their centres of gravity, as the dynamics take
  // them) for efforts T at the poses last computed; for checks against the inverse dynamics.
  const std::vector<BodyWrench>& external() const { return external_; }
  const KinematicsWorkspace& kinematics() const { return kin_; }

 private:
  void Evaluate(In z, In zd, In T) const;  // poses, velocities, external_, eom_, Lm_, rhs_
  void SolveM(Eigen::Ref<Eigen::VectorXd> zdd) const;  // z̈ = M⁻¹ rhs_ (after Evaluate)

  struct PriorRow {
    int a, b;  // b = −1: w·z_a
    double w;
  };
  const Model& model_;
  std::vector<PriorRow> priors_;
  double contact_weight_ = 0;
  int nz_, nj_, nf_;
  mutable KinematicsWorkspace kin_, obs_;
  mutable EquationsOfMotion eom_;
  mutable std::vector<BodyWrench> external_;
  mutable Eigen::MatrixXd Lm_;  // M's Cholesky factor (lower)
  mutable Eigen::VectorXd rhs_;
  mutable Eigen::MatrixXd cols_;  // generalized forces of the efforts, n_z × n_T
  mutable Eigen::MatrixXd W_, LM_;  // L_c⁻¹C, L_c⁻¹M
  mutable Eigen::MatrixXd Y_, Nss_;  // D's null space: columns of I − C⁺C, their Gram matrix
  mutable Eigen::MatrixXd Lc_;        // C Cᵀ's Cholesky factor L_c (lower)
  mutable Eigen::MatrixXd Minv_, work_;  // M⁻¹ (Jacobians), a workspace
  mutable std::vector<OriginWrench> fixed_;  // the full F: the feet's wrenches about the ankles
  mutable InverseDynamicsDerivatives id_derivatives_;
  mutable Eigen::VectorXd T_id_;
  mutable Eigen::MatrixXd dTz_, dTzd_, MBt_;  // MBt_: M⁻¹Bᵀ
  mutable Eigen::MatrixXd Mj_;  // M at the last Jacobians' state
  mutable Eigen::MatrixXd Jp_;  // a contact point's Jacobian
};

}  // namespace myolive::biomech
