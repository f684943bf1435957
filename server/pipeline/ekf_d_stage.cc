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

EkfDStage::EkfDStage(const Model& model, double rate, double delay, int threads)
    : model_(model),
      plant_(model, biomech::FullBodyPriors::Recommended()),
      ekf_(plant_, Options(model, rate, threads)),
      dynamics_(model),
      dt_(1 / rate),
      delay_(delay),
      kin_(model),
      plates_on_(model.num_bodies()),
      lowest_(model.feet.size(), INFINITY),
      y_(Eigen::VectorXd::Zero(plant_.num_marker_coordinates())),
      r_(plant_.num_measured_efforts()),
      T_(plant_.num_efforts()),
      zdd_(model.num_dofs),
      p0_(2 * model.num_dofs + plant_.num_efforts()),
      m_k_(3 * model.num_markers()) {
  const int nz = model.num_dofs;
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
  biomech::CalcBodyPoses(model_, z, &kin_);  // the EKF-K's ankles set the floor
  for (int s = 0; s < nf; ++s) lowest_[s] = std::min(lowest_[s], kin_.p_WB[model_.feet[s]].z());
  if (!running_ && t < stretch_ + delay_) return false;
  if (running_) {
    biomech::CalcMarkerPositions(model_, &kin_);  // the EKF-K's, for NearTheEkfK
    m_k_ = kin_.m;
    y_.head(3 * nm) = y;
    ekf_.Predict(y_);  // the markers' part of the correction formed during the prediction
    biomech::CalcBodyPoses(model_, ekf_.z(), &kin_);
  }
  // A foot's wrench about its centre of gravity ↔ about its ankle (the plant's), at kin_'s poses.
  auto lever = [&](int s) {
    return Eigen::Vector3d(biomech::CenterOfGravity(model_, kin_, model_.feet[s]) - kin_.p_WB[model_.feet[s]]);
  };
  // The feet's reactions: the plates' at this pose, zero in the air; a foot on the ground beside
  // the plates stops the EKF-D (unmeasured, its reaction state runs away within a few frames).
  biomech::AssignPlatesToFeet(model_, kin_, plates.data(), static_cast<int>(plates.size()), 1.0, &assignment_,
                              &plates_on_);
  for (int s = 0; s < nf; ++s) {
    bool loaded = false;
    for (int p = 0; p < assignment_.num_plates; ++p) loaded |= assignment_.foot[p] == s && assignment_.reading[p].loaded;
    const biomech::BodyWrench& w = plates_on_[model_.feet[s]];
    if (loaded) {
      r_.segment<6>(6 * s) << w.f_W, w.n_WG + lever(s).cross(w.f_W);
    } else if (kin_.p_WB[model_.feet[s]].z() > lowest_[s] + kAirborne) {
      r_.segment<6>(6 * s).setZero();
    } else {
      running_ = false;
      return false;
    }
  }
  if (!running_) {
    T_.head(nj) = T.tail(nj);
    for (int s = 0; s < nf; ++s) {
      const biomech::BodyWrench& w = external[model_.feet[s]];
      T_.segment<3>(nj + 6 * s) = w.f_W;
      T_.segment<3>(nj + 6 * s + 3) = w.n_WG + lever(s).cross(w.f_W);
    }
    ekf_.Initialize(z, zd, T_, p0_);
    running_ = true, ++starts_;
  } else {
    if (!ekf_.Correct(r_) || !ekf_.x().allFinite() || !NearTheEkfK()) {
      running_ = false;
      return false;
    }
  }
  dynamics_.Accelerations(ekf_.z(), ekf_.zd(), ekf_.T(), zdd_);
  return true;
}

}  // namespace myolive::pipeline
