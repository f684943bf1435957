#include "server/pipeline/tracker.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "server/biomech/body_parameters.h"

namespace myolive::pipeline {

using Clock = std::chrono::steady_clock;
using biomech::Model;

namespace {
double Micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}
}  // namespace

TrackerFilter ParseTrackerFilter(const std::string& s) {
  if (s == "ekf-k") return TrackerFilter::kEkfK;
  if (s == "ekf-d") return TrackerFilter::kEkfD;
  throw std::invalid_argument("unknown filter '" + s + "' (ekf-k|ekf-d)");
}
const char* ToString(TrackerFilter f) { return f == TrackerFilter::kEkfD ? "ekf-d" : "ekf-k"; }

Eigen::Ref<const Eigen::VectorXd> Tracker::z() const {
  if (lag_) return Held().z;
  if (dynamic_) return ekf_d_->z();
  return ekf_->z();
}
Eigen::Ref<const Eigen::VectorXd> Tracker::zd() const {
  if (lag_) return Held().zd;
  if (dynamic_) return ekf_d_->zd();
  return ekf_->zd();
}
Eigen::Ref<const Eigen::VectorXd> Tracker::zdd() const {
  if (lag_) return Held().zdd;
  if (dynamic_) return ekf_d_->zdd();
  return ekf_->zdd();
}

Tracker::Tracker(const Model& reference, const TrackerOptions& options, const Model* calibrated)
    : reference_(reference), opt_(options), model_(calibrated ? *calibrated : reference),
      scaled_(calibrated != nullptr), dyn_(reference), points_(3, biomech::kMaxPoints),
      P_post_(reference.num_dofs, reference.num_dofs), dP_(reference.num_dofs, reference.num_dofs),
      y_(3 * reference.num_markers()), marker_of_point_(kMaxInputColumns, -1),
      index_of_point_(biomech::kMaxPoints) {
  ekf_ = std::make_unique<biomech::EkfK>(model_, opt_.ekf);
  kin_ = std::make_unique<biomech::KinematicsWorkspace>(model_);
  labeler_ = std::make_unique<biomech::OnlineLabeler>(model_, opt_.online);
  if (opt_.filter == TrackerFilter::kEkfD) {
    if (opt_.ekf_d_lag < 0) throw std::invalid_argument("the EKF-D's smoother lag must be 0 or more frames");
    lag_ = opt_.ekf_d_lag;
    ekf_d_ = std::make_unique<EkfDStage>(model_, opt_.rate, opt_.ekf_d_delay, opt_.ekf_d_threads, lag_);
  }
  if (lag_) {
    held_.resize(lag_ + 1);
    for (HeldFrame& h : held_) {
      const int nz = model_.num_dofs;
      h.z.setZero(nz), h.zd.setZero(nz), h.zdd.setZero(nz);
      h.external.resize(model_.num_bodies());
      h.marker_of_point.assign(kMaxInputColumns, -1);
    }
  }
}

void Tracker::Hold() {
  HeldFrame& h = HeldAt(steps_);
  h.r = result_;
  h.marker_of_point = marker_of_point_;
  h.estimated = {};
  if (result_.tracked) {
    if (dynamic_) {
      h.z = ekf_d_->z(), h.zd = ekf_d_->zd(), h.zdd = ekf_d_->zdd();
    } else {
      h.z = ekf_->z(), h.zd = ekf_->zd(), h.zdd = ekf_->zdd();
    }
    h.external = dyn_.external;
    h.assignment = assignment_;
    for (size_t s = 0; s < 2 && s < model_.feet.size(); ++s) h.estimated[s] = dynamic_ && ekf_d_->estimated(static_cast<int>(s));
  }
  if (dynamic_ && ekf_d_->smoothed()) {  // frame k − lag, of this run of the EKF-D
    HeldFrame& o = HeldAt(steps_ - lag_);
    o.z = ekf_d_->smoothed_z(), o.zd = ekf_d_->smoothed_zd(), o.zdd = ekf_d_->smoothed_zdd();
    o.external = ekf_d_->smoothed_external();
    o.r.smoothed = true;
  }
  ++steps_;
}

void Tracker::Report(long step) {
  const HeldFrame& h = HeldAt(step);
  result_ = h.r;
  result_.reported = true;
  if (!h.r.tracked) return;
  biomech::CalcBodyPoses(model_, h.z, kin_.get());
  biomech::CalcBodyVelocities(model_, h.zd, kin_.get());
  dyn_.external = h.external;
  biomech::SolveInverseDynamics(model_, *kin_, h.zd, h.zdd, &dyn_);
}

const TrackResult& Tracker::Flush() {
  if (next_ < steps_) {
    Report(next_++);
  } else {
    result_ = TrackResult();
    result_.reported = false;
  }
  return result_;
}

bool Tracker::Initialize(const Eigen::Ref<const Eigen::Matrix3Xd>& pts, bool labeled) {
  const Model& templ = scaled_ ? model_ : reference_;
  const int nm = templ.num_markers(), np = static_cast<int>(pts.cols());
  double s = 1, yaw = 0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::VectorXd z_found;  // labeled from any pose: the pose the segments gave
  y_.setConstant(NAN);
  if (labeled) {
    // Known correspondences: a similarity fit of the reference pose, yaw only.
    const Eigen::Matrix3Xd T = biomech::ReferencePoseMarkers(templ);
    std::vector<int> vis;
    for (int i = 0; i < std::min(nm, np); ++i)
      if (pts.col(i).allFinite()) vis.push_back(i), y_.segment<3>(3 * i) = pts.col(i);
    if (vis.size() < 4) {
      failure_ = "fewer than 4 of the protocol's markers visible (" + std::to_string(vis.size()) + ")";
      return false;
    }
    Eigen::Matrix3Xd a(3, vis.size()), b(3, vis.size());
    for (size_t c = 0; c < vis.size(); ++c) a.col(c) = T.col(vis[c]), b.col(c) = pts.col(vis[c]);
    Eigen::Matrix3d R;
    biomech::FitSimilarity(a, b, /*yaw_only=*/true, 0.6, 1.6, &s, &R, &translation);
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {
    // A calibrated subject (its markers' places known) is labeled from its segments' clusters in
    // any pose, where its protocol allows (LabelFromAnyPose) — and then only so: the reference
    // pose's template, looser, matched a calibrated subject mid-stride with swapped legs — else
    // from the reference pose.
    biomech::InitialLabeling lab;
    const bool any_pose = scaled_ && biomech::TwinMarkers(model_, opt_.any_pose.tolerance).empty();
    if (any_pose) lab = biomech::LabelFromAnyPose(model_, pts, opt_.any_pose), result_.any_pose = lab.ok;
    else lab = biomech::LabelFromReferencePose(templ, pts, opt_.initial);
    if (!lab.ok) {
      failure_ = any_pose ? "labeling from any pose found the subject's segments in no pose (rms " +
                                std::to_string(static_cast<int>(std::lround(lab.rms * 1e3))) + " mm, " +
                                std::to_string(lab.matched) + " of " + std::to_string(nm) + " markers)"
                          : "initial labeling found no match to the reference pose (the subject must stand near it)";
      return false;
    }
    for (int i = 0; i < nm; ++i)
      if (lab.point_of_marker[i] >= 0) {
        y_.segment<3>(3 * i) = pts.col(lab.point_of_marker[i]);
        marker_of_point_[lab.point_of_marker[i]] = i;
      }
    s = lab.scale, yaw = lab.yaw, translation = lab.translation, z_found = lab.z;
  }
  // Starting pose: the reference pose turned by yaw and placed; every absolute body shares it
  // (from any pose: the pose the segments' fits gave).
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(templ.num_dofs);
  if (z_found.size() == templ.num_dofs) {
    z0 = z_found;
  } else {
    for (const biomech::Body& b : templ.bodies) {
      if (b.joint == biomech::JointType::kFree) {
        z0.segment<3>(b.first_dof) = translation;
        z0[b.first_dof + 5] = yaw;
      } else if (b.joint == biomech::JointType::kSpherical) {
        z0[b.first_dof + 2] = yaw;
      }
    }
  }
  biomech::ScalingOptions so = opt_.scaling;
  so.solve_scale = !scaled_;
  if (labeled) {
    // Labels given: a large residual means this lab placed markers differently from the
    // protocol's nominal positions (the adjustment below fixes that), not a swap; a calibrated
    // subject's markers fit well, but the frame may be anywhere in a stride, far from the
    // reference pose the fit starts from.
    if (!scaled_) {
      so.max_rms = std::max(so.max_rms, opt_.labeled_max_rms);
      so.max_marker = std::max(so.max_marker, opt_.labeled_max_marker);
    }
    so.max_iterations = std::max(so.max_iterations, 150);
  }
  if (scaled_) so.joint_prior_sigma.setZero();  // the calibration's pose prior, not a track's
  const Eigen::VectorXd k0 = scaled_ ? model_.k : Eigen::VectorXd::Constant(templ.num_scale_factors, s);
  // Labeled calibration: wand markers do not pull the scale factors (AdjustMarkers places them).
  y_fit_ = y_;
  if (labeled && !scaled_)
    for (int i = 0; i < nm; ++i)
      if (templ.markers[i].placement_free) y_fit_.segment<3>(3 * i).setConstant(NAN);
  Eigen::VectorXd z_start = z0, k_start = k0;
  if (labeled && !scaled_ && opt_.anatomical_joint_centres) {
    so.joint_centres = biomech::PlugInGaitJointCentres(templ, y_, opt_.measurements);
    if (opt_.measurements.wand_plane) {
      // What the measurements would give, from a first fit: the chord function on the wands.
      const biomech::ScalingResult first = biomech::SolveScaling(templ, y_fit_, z0, k0, so);
      if (first.ok()) {
        biomech::Model scaled = templ;
        biomech::ApplyScaleFactors(first.k, &scaled);
        biomech::KinematicsWorkspace kin(scaled);
        biomech::CalcBodyPoses(scaled, first.z, &kin);
        so.joint_centres = biomech::PlugInGaitJointCentres(scaled, y_, opt_.measurements, &kin);
        z_start = first.z, k_start = first.k;
      }
    }
  }
  scaling_ = biomech::SolveScaling(templ, y_fit_, z_start, k_start, so);
  if (!scaling_.ok()) {
    const int w = scaling_.worst_marker_index;
    failure_ = std::string(scaled_ ? "pose fit" : "scaling") + " failed: " + biomech::ToString(scaling_.status) +
               ", rms " + std::to_string(static_cast<int>(std::lround(scaling_.rms * 1e3))) + " mm (limit " +
               std::to_string(static_cast<int>(std::lround(so.max_rms * 1e3))) + "), worst marker " +
               (w >= 0 ? templ.markers[w].name : std::string("?")) + " " +
               std::to_string(static_cast<int>(std::lround(scaling_.worst_marker * 1e3))) + " mm (limit " +
               std::to_string(static_cast<int>(std::lround(so.max_marker * 1e3))) + ")";
    return false;
  }
  if (!scaled_) {
    model_ = reference_;
    biomech::ApplyScaleFactors(scaling_.k, &model_);
    biomech::ScaleBodySegmentParameters(opt_.subject_mass, &model_);
    biomech::AdjustMarkers(scaling_.z, y_, &model_);
    scaled_ = true;
  }
  ekf_->Initialize(scaling_.z);
  P_post_ = ekf_->P().topLeftCorner(model_.num_dofs, model_.num_dofs);
  biomech::CalcObservation(model_, ekf_->z(), kin_.get());
  labeler_->Remember(y_, kin_->m, /*reset=*/true);
  return true;
}

void Tracker::InverseDynamics(const std::vector<biomech::PlateSample>& plates) {
  biomech::SolveInverseDynamicsWithPlates(model_, ekf_->z(), ekf_->zd(), ekf_->zdd(),
                                          plates.data(), static_cast<int>(plates.size()),
                                          kin_.get(), &dyn_, &assignment_);
}

const TrackResult& Tracker::Step(double t, const Eigen::Ref<const Eigen::Matrix3Xd>& in,
                                 bool labeled, const std::vector<biomech::PlateSample>& plates) {
  TrackResult& r = result_;
  r = TrackResult();
  dynamic_ = false;
  const int nm = model_.num_markers();
  // Finite points only, at most kMaxPoints (the rest are dropped and counted).
  int np = 0;
  for (int j = 0; j < in.cols(); ++j) {
    if (j >= kMaxInputColumns) {
      ++r.dropped_points;
      continue;
    }
    if (labeled) {
      if (j >= nm) break;
      points_.col(j) = in.col(j);  // keep marker order; NaN = missing
      index_of_point_[j] = j;
      np = j + 1;
      continue;
    }
    if (!in.col(j).allFinite() || (in.col(j).array().abs() > 1e4).any()) continue;
    if (np == biomech::kMaxPoints) {
      ++r.dropped_points;
      continue;
    }
    index_of_point_[np] = j;
    points_.col(np++) = in.col(j);
  }
  std::fill(marker_of_point_.begin(), marker_of_point_.end(), -1);
  const auto pts = points_.leftCols(np);
  const auto t0 = Clock::now();
  if (state_ == TrackState::kTracking) {
    const double dt = t - t_prev_;
    if (!(dt > 0) || dt > opt_.max_gap) {
      state_ = TrackState::kWaiting;
      r.rebooted = true;
      ++reboots_;
    }
  }
  if (state_ == TrackState::kWaiting) {
    if (np >= 4 && Initialize(pts, labeled)) {
      state_ = TrackState::kTracking;
      r.initialized = r.tracked = true;
      r.markers_used = 0;
      for (int i = 0; i < nm; ++i) r.markers_used += y_.segment<3>(3 * i).allFinite();
      r.lost = nm - r.markers_used;
      bad_frames_ = 0;
    }
    r.times.init_us = Micros(t0, Clock::now());
  } else {
    ekf_->Predict(t - t_prev_);
    biomech::CalcObservation(model_, ekf_->z(), kin_.get());
    const auto t1 = Clock::now();
    if (labeled) {
      y_.setConstant(NAN);
      for (int i = 0; i < np; ++i) {
        y_.segment<3>(3 * i) = pts.col(i);
        if (pts.col(i).allFinite()) marker_of_point_[i] = i;
      }
    } else {
      const int n = model_.num_dofs;
      dP_ = ekf_->P().topLeftCorner(n, n) - P_post_;
      const biomech::LabelingStats st = labeler_->Label(
          model_, *kin_, ekf_->P().topLeftCorner(n, n), dP_, pts, &y_, marker_of_point_.data());
      r.unassigned_points = st.unassigned_points;
    }
    const auto t2 = Clock::now();
    const biomech::CorrectStatus cs = ekf_->Correct(model_, *kin_, y_);
    P_post_ = ekf_->P().topLeftCorner(model_.num_dofs, model_.num_dofs);
    if (!labeled) {  // residuals at the corrected state, for the next frame's labeling
      biomech::CalcBodyPoses(model_, ekf_->z(), kin_.get());
      biomech::CalcMarkerPositions(model_, kin_.get());
      labeler_->Remember(y_, kin_->m);
    }
    const auto t3 = Clock::now();
    r.times.label_us = Micros(t1, t2);
    r.times.ekf_us = Micros(t0, t1) + Micros(t2, t3);
    r.markers_used = ekf_->last_markers_used();
    r.lost = nm - r.markers_used;
    r.nis = ekf_->last_nis();
    r.tracked = cs == biomech::CorrectStatus::kUpdated || cs == biomech::CorrectStatus::kNoMarkers;
    const bool bad = r.lost > opt_.reboot_lost_fraction * nm || r.nis > opt_.reboot_nis ||
                     cs == biomech::CorrectStatus::kNumericalFailure || !ekf_->x().allFinite();
    bad_frames_ = bad ? bad_frames_ + 1 : 0;
    if (bad_frames_ >= opt_.reboot_frames || !ekf_->x().allFinite()) {
      state_ = TrackState::kWaiting;
      r.rebooted = true;
      r.tracked = false;
      ++reboots_;
    }
  }
  if (ekf_d_ && !r.tracked) ekf_d_->Reset();
  if (r.tracked) {
    const auto t4 = Clock::now();
    InverseDynamics(plates);
    if (ekf_d_) {
      // The EKF-D from the EKF-K's frame (its labels, state and inverse dynamics); when it
      // gives the estimate, the inverse dynamics at its state (z̈ from its dynamics, the feet's
      // reactions its own) gives the efforts: its efforts to rounding, with the root's residual.
      const auto td = Clock::now();
      dynamic_ = r.dynamic = ekf_d_->Step(t, ekf_->z(), ekf_->zd(), dyn_.T, dyn_.external, y_, plates);
      if (dynamic_) {
        biomech::CalcBodyPoses(model_, ekf_d_->z(), kin_.get());
        biomech::CalcBodyVelocities(model_, ekf_d_->zd(), kin_.get());
        dyn_.external = ekf_d_->external();
        biomech::SolveInverseDynamics(model_, *kin_, ekf_d_->zd(), ekf_d_->zdd(), &dyn_);
      }
      r.times.ekf_d_us = Micros(td, Clock::now());
    }
    r.times.id_us = Micros(t4, Clock::now()) - r.times.ekf_d_us;
  }
  // Labels back to the caller's point indices.
  if (!labeled) {
    for (int j = np - 1; j >= 0; --j) {
      const int m = marker_of_point_[j];
      marker_of_point_[j] = -1;
      marker_of_point_[index_of_point_[j]] = m;
    }
  }
  r.state = state_;
  t_prev_ = t;
  if (lag_) {
    Hold();
    if (steps_ - next_ > lag_) {
      Report(next_++);
    } else {
      result_ = TrackResult();
      result_.reported = false;
    }
  }
  return r;
}

}  // namespace myolive::pipeline
