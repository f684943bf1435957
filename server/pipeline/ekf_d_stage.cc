#include "server/pipeline/ekf_d_stage.h"

#include <cmath>
#include <stdexcept>

namespace myolive::pipeline {

using biomech::Model;

namespace {
biomech::EkfDOptions Options(const Model& model, double rate, int threads) {
  if (!(rate > 0)) throw std::invalid_argument("the EKF-D needs the camera rate (its step is fixed)");
  if (model.feet.empty()) throw std::invalid_argument("the EKF-D needs a model with feet");
  biomech::EkfDOptions o = biomech::FullBodyEkfDOptions(model, rate);
  o.threads = threads;
  return o;
}
}  // namespace

EkfDStage::EkfDStage(const Model& model, double rate, double delay, int threads, int lag)
    : model_(model),
      plant_(model, biomech::FullBodyPriors::Recommended()),
      ekf_(plant_, Options(model, rate, threads)),
      dynamics_(model),
      dt_(1 / rate),
      delay_(delay),
      kin_(model),
      plates_on_(model.num_bodies()),
      ground_(model, plant_),
      rows_(biomech::GroundSupport::kMaxRows, plant_.num_measured_efforts()),
      feet_(model.feet.size(), biomech::GroundSupport::Foot::kMeasured),
      y_(Eigen::VectorXd::Zero(plant_.num_marker_coordinates())),
      r_(plant_.num_measured_efforts()),
      T_(plant_.num_efforts()),
      zdd_(model.num_dofs),
      p0_(2 * model.num_dofs + plant_.num_efforts()),
      m_k_(3 * model.num_markers()),
      id_(model),
      rest_(Eigen::VectorXd::Zero(model.num_dofs)),
      zdd_s_(model.num_dofs),
      external_s_(model.num_bodies()) {
  const int nz = model.num_dofs;
  if (lag > 0) smoother_ = std::make_unique<biomech::FixedLagSmoother>(2 * nz + plant_.num_efforts(), lag, ekf_.options());
  p0_ << Eigen::VectorXd::Constant(nz, 1e-4), Eigen::VectorXd::Constant(nz, 1e-2),
      Eigen::VectorXd::Constant(plant_.num_efforts(), 1e-2);
}

bool EkfDStage::NearTheEkfK() {
  // The markers' places, not the coordinates: the poorly observed ones (a shank's or a hand's
  // axial rotation, the toes) differ between the filters by 0.4 rad without a lost track.
  biomech::CalcBodyPoses(model_, ekf_.z(), &kin_);
  biomech::CalcMarkerPositions(model_, &kin_);
  double sum = 0;
  for (int i = 0; i < model_.num_markers(); ++i) sum += (kin_.m.segment<3>(3 * i) - m_k_.segment<3>(3 * i)).norm();
  return sum < kMaxDeparture * model_.num_markers();
}

bool EkfDStage::Step(double t, const Eigen::Ref<const Eigen::VectorXd>& z, const Eigen::Ref<const Eigen::VectorXd>& zd,
                     const Eigen::VectorXd& T, const std::vector<biomech::BodyWrench>& external,
                     const Eigen::Ref<const Eigen::VectorXd>& y, const std::vector<biomech::PlateSample>& plates) {
  const int nz = model_.num_dofs, nj = nz - 6, nf = static_cast<int>(model_.feet.size());
  const int nm = model_.num_markers();
  if (!have_time_ || std::abs(t - t_prev_ - dt_) > 0.5 * dt_) running_ = false, stretch_ = t;
  have_time_ = true, t_prev_ = t;
  biomech::CalcBodyPoses(model_, z, &kin_);
  biomech::CalcBodyVelocities(model_, zd, &kin_);
  ground_.Observe(kin_);  // the EKF-K's kinematics tell the feet on the ground
  smoothed_ = false;
  if (!running_ && t < stretch_ + delay_) return false;
  if (running_) {
    biomech::CalcMarkerPositions(model_, &kin_);  // the EKF-K's, for NearTheEkfK
    m_k_ = kin_.m;
    y_.head(3 * nm) = y;
    ekf_.Predict(y_);  // the markers' part of the correction formed during the prediction
    if (smoother_) smoother_->Predicted(ekf_.x(), ekf_.P(), ekf_.SmootherTransition());
    biomech::CalcBodyPoses(model_, ekf_.z(), &kin_);
  }
  // A foot's wrench about its centre of gravity ↔ about its ankle (the plant's), at kin_'s poses.
  auto lever = [&](int s) {
    return Eigen::Vector3d(biomech::CenterOfGravity(model_, kin_, model_.feet[s]) - kin_.p_WB[model_.feet[s]]);
  };
  // The feet's reactions: the plates' at this pose, zero in the air, unmeasured (free) on the
  // ground beside the plates.
  biomech::AssignPlatesToFeet(model_, kin_, plates.data(), static_cast<int>(plates.size()), 1.0, &assignment_,
                              &plates_on_);
  for (int s = 0; s < nf; ++s) {
    bool loaded = false;
    for (int p = 0; p < assignment_.num_plates; ++p) loaded |= assignment_.foot[p] == s && assignment_.reading[p].loaded;
    const biomech::BodyWrench& w = plates_on_[model_.feet[s]];
    feet_[s] = loaded ? biomech::GroundSupport::Foot::kMeasured : ground_.Unmeasured(s);
    if (loaded)
      r_.segment<6>(6 * s) << w.f_W, w.n_WG + lever(s).cross(w.f_W);
    else if (feet_[s] == biomech::GroundSupport::Foot::kAir)
      r_.segment<6>(6 * s).setZero();
    else
      r_.segment<6>(6 * s).setConstant(NAN);
  }
  if (!running_) {
    // From the inverse dynamics: the measured feet's wrenches; a foot beside the plates carries
    // its share of the root's residual (the wrench no plate measured), and the joint efforts are
    // made consistent with it (they carried none of its load: started so, the toes spun 20 cm in
    // the first frame). The efforts are linear in the external wrenches: their change is the
    // inverse dynamics' with those wrenches alone (at rest, z̈ = 0) less its without.
    int free = 0;
    for (int s = 0; s < nf; ++s) free += feet_[s] == biomech::GroundSupport::Foot::kFree;
    const Eigen::Vector3d F_res = T.head<3>(), n_res = T.segment<3>(3), P = z.head<3>();
    for (auto& w : id_.external) w = biomech::BodyWrench();
    for (int s = 0; s < nf; ++s) {
      const int b = model_.feet[s];
      auto Ts = T_.segment<6>(nj + 6 * s);
      if (feet_[s] == biomech::GroundSupport::Foot::kFree) {
        const Eigen::Vector3d F = F_res / free, n_a = (n_res + (P - kin_.p_WB[b]).cross(F_res)) / free;
        Ts << F, n_a;
        id_.external[b].f_W = F;
        id_.external[b].n_WG = n_a - lever(s).cross(F);
      } else {
        const biomech::BodyWrench& w = external[b];
        Ts << w.f_W, w.n_WG + lever(s).cross(w.f_W);
      }
    }
    T_.head(nj) = T.tail(nj);
    if (free > 0) {
      biomech::CalcBodyVelocities(model_, rest_, &kin_);
      biomech::SolveInverseDynamics(model_, kin_, rest_, rest_, &id_);
      T_.head(nj) += id_.T.tail(nj);
      for (auto& w : id_.external) w = biomech::BodyWrench();
      biomech::SolveInverseDynamics(model_, kin_, rest_, rest_, &id_);
      T_.head(nj) -= id_.T.tail(nj);
    }
    ekf_.Initialize(z, zd, T_, p0_);
    running_ = true, ++starts_;
    if (smoother_) smoother_->Reset(), smoother_->Corrected(ekf_.x(), ekf_.P());
  } else {
    ground_.Rows(kin_, ekf_.T(), z.head<3>(), T.head<6>(), feet_.data(), &rows_);  // kin_: the prediction's poses
    if (!ekf_.Correct(r_, rows_) || !ekf_.x().allFinite() || !NearTheEkfK()) {
      running_ = false;
      return false;
    }
    if (smoother_ && smoother_->Corrected(ekf_.x(), ekf_.P()) && smoother_->ready()) {
      const Eigen::VectorXd& xs = smoother_->smoothed();
      dynamics_.Accelerations(xs.head(nz), xs.segment(nz, nz), xs.tail(plant_.num_efforts()), zdd_s_);
      external_s_ = dynamics_.external();
      smoothed_ = true;
    }
  }
  dynamics_.Accelerations(ekf_.z(), ekf_.zd(), ekf_.T(), zdd_);
  return true;
}

}  // namespace myolive::pipeline
