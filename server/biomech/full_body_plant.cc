#include "server/biomech/full_body_plant.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "server/biomech/small_dense.h"

namespace myolive::biomech {

namespace {
// A⁻¹ = L⁻ᵀL⁻¹ from A's Cholesky factor L: the products with it are then matrix products,
// several times faster than triangular solves with as many right-hand sides at these sizes.
void InvertFromCholesky(const Eigen::MatrixXd& L, Eigen::MatrixXd* inverse, Eigen::MatrixXd* work) {
  InvertLower(L, *work);
  inverse->noalias() = work->transpose() * *work;
}

// A's Cholesky factor in place (NaN where A is not positive definite: every solve with it then
// shows the failure).
void Factor(Eigen::MatrixXd* A) {
  if (!CholeskyInPlace(*A)) A->setConstant(std::numeric_limits<double>::quiet_NaN());
}
}  // namespace

FullBodyPlant::FullBodyPlant(const Model& model, const FullBodyPriors& p)
    : model_(model),
      nz_(model.num_dofs),
      nj_(model.num_dofs - 6),
      nf_(static_cast<int>(model.feet.size())),
      kin_(model),
      obs_(model),
      eom_(model),
      external_(model.num_bodies()),
      Lm_(model.num_dofs, model.num_dofs),
      rhs_(model.num_dofs),
      cols_(model.num_dofs, model.num_dofs - 6 + 6 * model.feet.size()),
      W_(cols_.rows(), cols_.cols()),
      LM_(model.num_dofs, model.num_dofs),
      Y_(cols_.cols(), cols_.cols() - model.num_dofs),
      Nss_(cols_.cols() - model.num_dofs, cols_.cols() - model.num_dofs),
      Lc_(model.num_dofs, model.num_dofs),
      Minv_(model.num_dofs, model.num_dofs),
      work_(model.num_dofs, model.num_dofs),
      fixed_(model.num_bodies()),
      id_derivatives_(model),
      T_id_(model.num_dofs),
      dTz_(model.num_dofs, model.num_dofs),
      dTzd_(model.num_dofs, model.num_dofs),
      MBt_(model.num_dofs, model.num_dofs),
      Mj_(model.num_dofs, model.num_dofs),
      Jp_(3, model.num_dofs) {
  if (model.bodies.empty() || model.bodies[0].joint != JointType::kFree)
    throw std::invalid_argument("EKF-D full body: the root must be a free joint");
  auto weight = [&](double s2) { return p.sigma_marker / std::sqrt(s2); };
  for (const Body& b : model.bodies) {
    const bool relative = !HasAbsoluteOrientation(b.joint);
    const double s2 = relative ? p.sigma2_relative : p.sigma2;
    if (s2 > 0)
      for (int i = b.joint == JointType::kFree ? 3 : 0; i < b.num_dofs; ++i)
        priors_.push_back({b.first_dof + i, -1, weight(s2)});
    if (p.sigma2_axial > 0 && b.joint == JointType::kSpherical && b.parent >= 0) {
      const Body& P = model.bodies[b.parent];
      if (HasAbsoluteOrientation(P.joint))
        priors_.push_back({b.first_dof + 2, P.first_dof + (P.joint == JointType::kFree ? 5 : 2), weight(p.sigma2_axial)});
    }
  }
  if (p.sigma2_foot_roll > 0)
    for (int f : model.feet) {
      const Body& F = model.bodies[f];
      if (F.joint == JointType::kSpherical && F.parent >= 0 && model.bodies[F.parent].joint == JointType::kSpherical)
        priors_.push_back({F.first_dof, model.bodies[F.parent].first_dof, weight(p.sigma2_foot_roll)});
    }
  if (p.sigma_contact > 0) contact_weight_ = p.sigma_marker / p.sigma_contact;
}

Eigen::Vector3d FullBodyPlant::ContactPoint(int foot, int point) const {
  const FootContact c = FootContactPoints(model_, model_.feet[foot]);
  return point == 0 ? c.heel : c.ball;
}

void FullBodyPlant::Evaluate(In z, In zd, In T) const {
  CalcBodyPoses(model_, z, &kin_);
  CalcBodyVelocities(model_, zd, &kin_);
  for (auto& w : external_) w = BodyWrench();
  for (int f = 0; f < nf_; ++f) {
    const int b = model_.feet[f];
    // Moment about the ankle (the foot's origin) → about G: n_G = n_A + (A − G) × F.
    const Eigen::Vector3d F = T.segment<3>(nj_ + 6 * f);
    external_[b].f_W = F;
    external_[b].n_WG = T.segment<3>(nj_ + 6 * f + 3) - (kin_.R_WB[b] * model_.bodies[b].p_BG).cross(F);
  }
  CalcEquationsOfMotion(model_, kin_, zd, external_, &eom_);
  Lm_ = eom_.M;
  Factor(&Lm_);
  rhs_ = eom_.Q0;
  rhs_.noalias() += eom_.B.bottomRows(nj_).transpose() * T.head(nj_);
}

void FullBodyPlant::SolveM(Eigen::Ref<Eigen::VectorXd> zdd) const {
  zdd = rhs_;
  Lm_.triangularView<Eigen::Lower>().solveInPlace(zdd);
  Lm_.triangularView<Eigen::Lower>().transpose().solveInPlace(zdd);
}

void FullBodyPlant::Accelerations(In z, In zd, In T, Eigen::Ref<Eigen::VectorXd> zdd) const {
  Evaluate(z, zd, T);
  SolveM(zdd);
}

void FullBodyPlant::Jacobians(In z, In zd, In T, bool full, Eigen::Ref<Eigen::VectorXd> zdd,
                              Eigen::Ref<Eigen::MatrixXd> dz, Eigen::Ref<Eigen::MatrixXd> dzd,
                              Eigen::Ref<Eigen::MatrixXd> dT) const {
  Evaluate(z, zd, T);
  SolveM(zdd);
  // Generalized forces per unit effort: the joints' rows of B; a foot's force at G and its
  // moment about G (world axes) through the foot's rows of R ([ṙ_G; ω̄ in body axes]): the
  // moment about the ankle directly, the force also through its lever (A − G) ×.
  cols_.leftCols(nj_) = eom_.B.bottomRows(nj_).transpose();
  for (int f = 0; f < nf_; ++f) {
    const int b = model_.feet[f];
    const Eigen::Vector3d AG = -kin_.R_WB[b] * model_.bodies[b].p_BG;
    Eigen::Matrix3d lever;
    lever << 0, -AG.z(), AG.y(), AG.z(), 0, -AG.x(), -AG.y(), AG.x(), 0;
    auto moment = cols_.middleCols(nj_ + 6 * f + 3, 3);
    auto force = cols_.middleCols(nj_ + 6 * f, 3);
    moment.noalias() = eom_.R.middleRows(6 * b + 3, 3).transpose() * kin_.R_WB[b].transpose();
    force = eom_.R.middleRows(6 * b, 3).transpose();
    force.noalias() += moment * lever;
  }
  Mj_ = eom_.M;  // for EffortPseudoInverse, which may run beside Accelerations
  InvertFromCholesky(Lm_, &Minv_, &work_);
  // The joints' columns of C are those of Bᵀ: M⁻¹C's from M⁻¹Bᵀ, which the full F needs too.
  MBt_.noalias() = Minv_ * eom_.B.transpose();
  dT.leftCols(nj_) = MBt_.rightCols(nj_);
  dT.rightCols(6 * nf_).noalias() = Minv_ * cols_.rightCols(6 * nf_);
  if (!full) return;
  // ∂z̈/∂(z, ż) = −M⁻¹ Bᵀ ∂T_ID/∂(z, ż) at this z̈, the feet's wrenches held about their
  // ankles (the inverse dynamics' efforts are the state's joint efforts there, with no
  // residual on the root, whatever B is: so only ∂T_ID enters).
  for (int f = 0; f < nf_; ++f) {
    const int b = model_.feet[f];
    fixed_[b].f_W = T.segment<3>(nj_ + 6 * f);
    fixed_[b].n_WO = T.segment<3>(nj_ + 6 * f + 3);
  }
  id_derivatives_.Calc(z, zd, zdd, fixed_, &T_id_, &dTz_, &dTzd_);
  dz.noalias() = -MBt_ * dTz_;
  dzd.noalias() = -MBt_ * dTzd_;
}

void FullBodyPlant::EffortPseudoInverse(const Eigen::Ref<const Eigen::MatrixXd>& /*dT*/,
                                        Eigen::Ref<Eigen::MatrixXd> Dp, Eigen::Ref<Eigen::MatrixXd> Z) const {
  // C Cᵀ = L Lᵀ and W = L⁻¹C (orthonormal rows): C⁺ = Cᵀ(C Cᵀ)⁻¹ = Wᵀ L⁻¹, so D⁺ = Wᵀ (L⁻¹M)
  // and N = I − C⁺C = I − WᵀW.
  Lc_.setZero();
  Lc_.selfadjointView<Eigen::Lower>().rankUpdate(cols_);
  Factor(&Lc_);
  InvertLower(Lc_, work_);
  W_.noalias() = work_.triangularView<Eigen::Lower>() * cols_;
  LM_.noalias() = work_.triangularView<Eigen::Lower>() * Mj_;
  Dp.noalias() = W_.transpose() * LM_;
  // D's null space is C's, the range of N = I − C⁺C. A null vector's last foot's wrench follows
  // from the other feet's (the root's balance) and its joint efforts from all of them (the joints'
  // columns are independent): so the columns of N at the other feet's n_T − n_z reactions, Y,
  // span it, and Z = Y L⁻ᵀ is orthonormal for YᵀY = E_sᵀ N E_s = N_ss = L Lᵀ (N a symmetric
  // projector).
  const int nn = num_efforts() - nz_, s0 = nj_;
  Y_.noalias() = -W_.transpose() * W_.middleCols(s0, nn);
  Y_.middleRows(s0, nn).diagonal().array() += 1.0;
  Nss_ = Y_.middleRows(s0, nn);
  if (!CholeskyInPlace(Nss_)) {  // not seen: the argument above fails only for a degenerate plant
    DynamicPlant::EffortPseudoInverse(Minv_ * cols_, Dp, Z);
    return;
  }
  Z = Y_;
  SolveLowerTransposedOnTheRight(Nss_, Z);
}

Eigen::Vector3d FullBodyPlant::ReactionMoment(In z, int foot, const Eigen::Vector3d& F,
                                              const Eigen::Vector3d& n_O) const {
  CalcBodyPoses(model_, z, &obs_);
  return n_O - obs_.p_WB[model_.feet[foot]].cross(F);
}

void FullBodyPlant::Markers(In z, Eigen::Ref<Eigen::VectorXd> m, Eigen::Ref<Eigen::MatrixXd> J) const {
  CalcObservation(model_, z, &obs_);
  const int nm = static_cast<int>(obs_.m.size());
  m.head(nm) = obs_.m;
  J.topRows(nm) = obs_.H;
  J.middleRows(nm, priors_.size()).setZero();
  for (size_t k = 0; k < priors_.size(); ++k) {
    const PriorRow& r = priors_[k];
    m[nm + k] = r.w * (z[r.a] - (r.b >= 0 ? z[r.b] : 0.0));
    J(nm + k, r.a) = r.w;
    if (r.b >= 0) J(nm + k, r.b) = -r.w;
  }
  if (contact_weight_ > 0)
    for (int f = 0; f < nf_; ++f)
      for (int c = 0; c < kContactPoints; ++c) {
        const int row = contact_row(f, c);
        m.segment<3>(row) = contact_weight_ * CalcPointJacobian(model_, obs_, model_.feet[f], ContactPoint(f, c), Jp_);
        J.middleRows<3>(row) = contact_weight_ * Jp_;
      }
}

EkfDOptions FullBodyEkfDChoices() {
  EkfDOptions o;
  o.sigma_marker = 0.02;
  o.linearization = EkfDLinearization::kFull;
  o.effort_noise = EkfDEffortNoise::kAccelerations;
  return o;
}

EkfDOptions FullBodyEkfDOptions(const Model& model, double rate) {
  EkfDOptions o = FullBodyEkfDChoices();
  o.dt = 1 / rate;
  const int nj = model.num_dofs - 6, nf = static_cast<int>(model.feet.size());
  o.sigma_t = Eigen::VectorXd::Constant(nj + 6 * nf, 50);
  for (int s = 0; s < nf; ++s) o.sigma_t.segment<3>(nj + 6 * s).setConstant(1000);
  o.sigma_plate = Eigen::VectorXd::Constant(6 * nf, 40);
  return o;
}

}  // namespace myolive::biomech
