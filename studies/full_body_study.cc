#include "studies/full_body_study.h"

#include <chrono>
#include <cmath>
#include <memory>

#include "server/biomech/fixed_lag_smoother.h"
#include "server/biomech/full_body_plant.h"
#include "server/biomech/ground_support.h"
#include "server/biomech/kinematics.h"
#include "server/pipeline/tracker.h"

namespace myolive::vlab {

using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

// A foot's ground force and moment about the lab's origin: from the plate under it, or the
// truth's (force at the centre of pressure plus the free moment).
void FootWrench(const Take& take, int f, int s, bool plate, Vector3d* F, Vector3d* n_O) {
  const FootTruth& ft = take.feet[f][s];
  if (plate) {
    *F = take.plates.row(f).segment<3>(6 * ft.plate).transpose();
    *n_O = take.plates.row(f).segment<3>(6 * ft.plate + 3).transpose() +
           take.model.force_plates[ft.plate].origin.cross(*F);  // about the plate's origin → the lab's
  } else {
    *F = ft.force;
    *n_O = ft.cop.cross(ft.force) + Vector3d(0, 0, ft.free_moment);
  }
}

}  // namespace

FullBodyEstimate RunFullBodyEkfD(const Take& take, const FullBodyStudyOptions& o,
                                 const FullBodyEstimate* kinematics) {
  const biomech::Model& m = take.model;
  biomech::FullBodyPriors priors = o.priors;
  priors.sigma_marker = o.ekf.sigma_marker;
  const bool contact = o.ground_contact && !o.all_feet && kinematics;
  if (!contact) priors.sigma_contact = 0;
  const biomech::FullBodyPlant plant(m, priors);
  biomech::EkfDOptions eo = o.ekf;
  const biomech::EkfDOptions table4 = biomech::FullBodyEkfDOptions(m, take.markers.rate);
  if (eo.sigma_t.size() != table4.sigma_t.size()) eo.sigma_t = table4.sigma_t;
  if (eo.sigma_plate.size() != table4.sigma_plate.size()) eo.sigma_plate = table4.sigma_plate;
  eo.dt = 1 / take.markers.rate;
  biomech::EkfD ekf(plant, eo);
  const int nz = m.num_dofs, nj = nz - 6, nf = static_cast<int>(m.feet.size()), nT = plant.num_efforts();
  FullBodyEstimate e;
  e.T = Eigen::MatrixXd::Constant(take.num_frames(), nj, NAN);
  e.reactions = Eigen::MatrixXd::Constant(take.num_frames(), 6 * nf, NAN);
  std::unique_ptr<biomech::GroundSupport> ground;
  if (contact) ground = std::make_unique<biomech::GroundSupport>(m, plant);
  biomech::EffortRows rows(biomech::GroundSupport::kMaxRows, 6 * nf);
  std::unique_ptr<biomech::FixedLagSmoother> smoother;
  if (o.smoother_lag > 0) smoother = std::make_unique<biomech::FixedLagSmoother>(2 * nz + nT, o.smoother_lag, eo);
  std::vector<biomech::GroundSupport::Foot> feet(nf);
  biomech::KinematicsWorkspace kin(m);
  int f0 = 0;
  while (f0 + 1 < take.num_frames() && take.time[f0] < o.start) ++f0;
  // The truth's efforts at the start: joints, then the feet's wrenches about their centres.
  VectorXd T0(nT);
  T0.head(nj) = take.T.row(f0).tail(nj).transpose();
  const VectorXd z0 = take.z.row(f0).transpose();
  for (int s = 0; s < nf; ++s) {
    Vector3d F, n_O;
    FootWrench(take, f0, s, false, &F, &n_O);
    T0.segment<3>(nj + 6 * s) = F;
    T0.segment<3>(nj + 6 * s + 3) = plant.ReactionMoment(z0, s, F, n_O);
  }
  VectorXd p0(2 * nz + nT);
  p0 << VectorXd::Constant(nz, 1e-6), VectorXd::Constant(nz, 1e-4), VectorXd::Constant(nT, 1e-6);
  ekf.Initialize(z0, take.zd.row(f0).transpose(), T0, p0);
  if (smoother) smoother->Corrected(ekf.x(), ekf.P());
  e.T.row(f0) = T0.head(nj).transpose();
  e.reactions.row(f0) = T0.tail(6 * nf).transpose();
  VectorXd r(6 * nf), y = VectorXd::Zero(plant.num_marker_coordinates());  // the priors' rows: 0
  const auto t0 = std::chrono::steady_clock::now();
  for (int f = f0 + 1; f < take.num_frames(); ++f) {
    y.head(take.markers.xyz.cols()) = take.markers.xyz.row(f).transpose();
    if (ground) {  // the EKF-K's kinematics tell the feet on the ground; the contact rows at the filter's estimate
      if (kinematics->z.row(f).allFinite()) {
        biomech::CalcBodyPoses(m, kinematics->z.row(f).transpose(), &kin);
        biomech::CalcBodyVelocities(m, kinematics->zd.row(f).transpose(), &kin);
        ground->Observe(kin);
      } else {
        ground->Reset();
      }
      if (plant.num_contact_rows() > 0) {
        biomech::CalcBodyPoses(m, ekf.z(), &kin);
        ground->ContactRows(kin, y);
      }
    }
    ekf.Predict(y);
    if (smoother) smoother->Predicted(ekf.x(), ekf.P(), ekf.SmootherTransition());
    const VectorXd z = ekf.z();
    for (int s = 0; s < nf; ++s) {
      const FootTruth& ft = take.feet[f][s];
      const bool on_plate = ft.plate >= 0, loaded = ft.force.z() > 0;
      feet[s] = biomech::GroundSupport::Foot::kMeasured;
      if (!on_plate && !o.all_feet && (ground ? ground->Unmeasured(s) == biomech::GroundSupport::Foot::kFree : loaded)) {
        r.segment<6>(6 * s).setConstant(NAN);
        feet[s] = biomech::GroundSupport::Foot::kFree;
        continue;
      }
      Vector3d F, n_O;
      FootWrench(take, f, s, on_plate, &F, &n_O);
      r.segment<3>(6 * s) = F;
      r.segment<3>(6 * s + 3) = plant.ReactionMoment(z, s, F, n_O);
    }
    rows.rows = 0;
    if (ground) {  // at the predicted poses
      biomech::CalcBodyPoses(m, z, &kin);
      ground->Rows(kin, ekf.T(), kinematics->z.row(f).head<3>().transpose(),
                   o.residual_rows ? VectorXd(kinematics->residual.row(f).transpose()) : VectorXd::Constant(6, NAN),
                   feet.data(), &rows);
    }
    const bool ok = ekf.Correct(r, rows);
    ++e.frames;
    // Lost: the coordinates' RMS error (rad or m) above the tolerance, or a runaway state.
    Eigen::Index worst = 0;
    const VectorXd dev = ekf.z() - take.z.row(f).transpose();
    dev.cwiseAbs().maxCoeff(&worst);
    const bool runaway = !ekf.x().allFinite() || ekf.zd().cwiseAbs().maxCoeff() > 1e3;
    if (!ok || runaway || std::sqrt(dev.squaredNorm() / nz) > o.lost_tolerance) {
      e.lost_at = take.time[f];
      e.lost_coordinate = m.dof_names[worst] + (ok ? "" : " (correction failed)");
      break;
    }
    e.T.row(f) = ekf.T().head(nj).transpose();
    e.reactions.row(f) = ekf.T().tail(6 * nf).transpose();
    if (smoother && smoother->Corrected(ekf.x(), ekf.P()) && smoother->ready()) {  // frame f − lag, smoothed
      const auto Ts = smoother->smoothed().tail(nT);
      e.T.row(f - o.smoother_lag) = Ts.head(nj).transpose();
      e.reactions.row(f - o.smoother_lag) = Ts.tail(6 * nf).transpose();
    }
  }
  e.cpu_seconds = Seconds(t0);
  return e;
}

FullBodyEstimate RunFullBodyEkfK(const Take& take) {
  const biomech::Model& m = take.model;
  pipeline::TrackerOptions to;
  to.ekf.sigma_w2 = 100.0 * 100.0;
  to.ekf.sigma_m2 = 0.01 * 0.01;
  pipeline::Tracker tracker(m, to, &m);
  const int nj = m.num_dofs - 6;
  FullBodyEstimate e;
  e.T = Eigen::MatrixXd::Constant(take.num_frames(), nj, NAN);
  e.z = e.zd = Eigen::MatrixXd::Constant(take.num_frames(), m.num_dofs, NAN);
  e.residual = Eigen::MatrixXd::Constant(take.num_frames(), 6, NAN);
  Eigen::Matrix3Xd pts(3, take.markers.num_markers());
  const auto t0 = std::chrono::steady_clock::now();
  for (int f = 0; f < take.num_frames(); ++f) {
    for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
    const auto& res = tracker.Step(take.time[f], pts, true, PlateSamples(take.plates, f));
    ++e.frames;
    if (!res.tracked) continue;
    e.T.row(f) = tracker.efforts().tail(nj).transpose();
    e.z.row(f) = tracker.z().transpose();
    e.zd.row(f) = tracker.zd().transpose();
    e.residual.row(f) = tracker.efforts().head(6).transpose();
  }
  e.cpu_seconds = Seconds(t0);
  return e;
}

double UnmeasuredVerticalForceRms(const Take& take, const FullBodyEstimate& e, double from, int* frames) {
  double sum = 0;
  int n = 0;
  for (int f = 0; f < take.num_frames(); ++f) {
    if (take.time[f] < from || !e.reactions.row(f).allFinite()) continue;
    for (int s = 0; s < 2; ++s) {
      const FootTruth& ft = take.feet[f][s];
      if (ft.plate >= 0 || !(ft.force.z() > 0)) continue;
      const double d = e.reactions(f, 6 * s + 2) - ft.force.z();
      sum += d * d, ++n;
    }
  }
  if (frames) *frames = n;
  return n ? 100 * std::sqrt(sum / n) / (take.mass * take.model.gravity.norm()) : NAN;
}

double SagittalEffortRms(const Take& take, const FullBodyEstimate& e, double from,
                         const FullBodyEstimate* same_frames_as) {
  const biomech::Model& m = take.model;
  std::vector<int> dofs;
  for (const char* b : {"thigh_r", "thigh_l", "shank_r", "shank_l", "foot_r", "foot_l"})
    dofs.push_back(m.bodies[m.FindBody(b).value].first_dof + 1 - 6);  // β: the sagittal angle
  double sum = 0;
  int n = 0;
  for (int f = 0; f < take.num_frames(); ++f) {
    if (take.time[f] < from || !e.T.row(f).allFinite()) continue;
    if (same_frames_as && !same_frames_as->T.row(f).allFinite()) continue;
    for (int j : dofs) {
      const double d = e.T(f, j) - take.T(f, j + 6);
      sum += d * d, ++n;
    }
  }
  return n ? std::sqrt(sum / n) / take.mass : NAN;
}

}  // namespace myolive::vlab
