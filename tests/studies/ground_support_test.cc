// The feet beside the plates (biomech::GroundSupport) and the EKF-D's effort pseudo-measurements
// (EffortRows), on the virtual lab: the rows against the plates they can stand for, the contact
// classification against the truth, and the plates-only gait kept on track.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "server/biomech/ground_support.h"
#include "server/models/model_loader.h"
#include "studies/full_body_study.h"

namespace myolive::vlab {
namespace {

using biomech::GroundSupport;

// A foot's truth as the plant's reaction states (force, moment about the ankle).
Eigen::Matrix<double, 6, 1> Reaction(const biomech::FullBodyPlant& plant, const Take& take, int k, int s) {
  const FootTruth& ft = take.feet[k][s];
  Eigen::Matrix<double, 6, 1> r;
  r << ft.force, plant.ReactionMoment(take.z.row(k).transpose(), s, ft.force,
                                      ft.cop.cross(ft.force) + Eigen::Vector3d(0, 0, ft.free_moment));
  return r;
}

// Rows that measure a foot's six reaction components with the plates' variance are the plate:
// Correct(r with that foot unmeasured, rows) equals Correct(r) (the rows applied one at a time
// first, the markers' innovations moved to the updated state) — a joint and a sequential update
// of the same linear measurements.
TEST(EkfDEffortRows, RowsMeasuringAFootsReactionEqualItsPlate) {
  SynthOptions so;
  so.motion = "jump", so.duration = 0.5, so.seed = 5;
  const Take take = GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  const biomech::Model& m = take.model;
  const biomech::FullBodyPlant plant(m, biomech::FullBodyPriors::Recommended());
  const biomech::EkfDOptions o = biomech::FullBodyEkfDOptions(m, so.rate);
  biomech::EkfD plate(plant, o), rows_filter(plant, o);
  const int nz = m.num_dofs, nj = nz - 6, nT = plant.num_efforts();
  Eigen::VectorXd T0(nT), p0(2 * nz + nT), r(12), r_rows(12), y = Eigen::VectorXd::Zero(plant.num_marker_coordinates());
  T0 << take.T.row(0).tail(nj).transpose(), Reaction(plant, take, 0, 0), Reaction(plant, take, 0, 1);
  p0 << Eigen::VectorXd::Constant(nz, 1e-4), Eigen::VectorXd::Constant(nz, 1e-2), Eigen::VectorXd::Constant(nT, 1e2);
  for (auto* f : {&plate, &rows_filter}) f->Initialize(take.z.row(0).transpose(), take.zd.row(0).transpose(), T0, p0);
  biomech::EffortRows rows(6, 12);
  rows.rows = 6;
  double worst_x = 0, worst_P = 0;
  for (int k = 1; k < take.num_frames(); ++k) {
    y.head(take.markers.xyz.cols()) = take.markers.xyz.row(k).transpose();
    r << Reaction(plant, take, k, 0), Reaction(plant, take, k, 1);
    r_rows = r;
    r_rows.tail(6).setConstant(NAN);
    for (int i = 0; i < 6; ++i) {
      rows.H.row(i).setZero();
      rows.H(i, 6 + i) = 1;
      rows.y[i] = r[6 + i];
      rows.var[i] = o.sigma_plate[6 + i] * o.sigma_plate[6 + i];
    }
    plate.Predict(y);
    rows_filter.Predict(y);
    ASSERT_TRUE(plate.Correct(r));
    ASSERT_TRUE(rows_filter.Correct(r_rows, rows));
    worst_x = std::max(worst_x, (plate.x() - rows_filter.x()).cwiseAbs().maxCoeff() / plate.x().cwiseAbs().maxCoeff());
    worst_P = std::max(worst_P, (plate.P() - rows_filter.P()).cwiseAbs().maxCoeff() / plate.P().cwiseAbs().maxCoeff());
  }
  std::printf("%d frames: state %.2e, covariance %.2e relative (largest entry)\n", take.num_frames() - 1, worst_x, worst_P);
  EXPECT_LT(worst_x, 1e-8);
  EXPECT_LT(worst_P, 1e-8);
  biomech::EffortRows bad(1, 12);
  bad.rows = 1, bad.var[0] = 0;
  plate.Predict(y);
  const Eigen::VectorXd before = plate.x();
  EXPECT_FALSE(plate.Correct(r, bad));  // a row without variance: nothing applied
  EXPECT_EQ((plate.x() - before).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_THROW(plate.Correct(r, bad), std::logic_error);  // the prediction is spent
}

// The contact classification from the EKF-K's kinematics (the paper's skin artefact) against the
// truth over a minute of walking with turns; and the split's rows against the truth's reactions
// in double support (the virtual lab shares a load by one ratio: its parallel-force rows hold to
// rounding; its centres of pressure lie within a few cm of the contact points' centres).
TEST(GroundSupport, TellsTheFeetOnTheGroundFromTheKinematics) {
  SynthOptions so;
  so.motion = "gait", so.duration = 30, so.seed = 11;
  const Take take = GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  const biomech::Model& m = take.model;
  const FullBodyEstimate k = RunFullBodyEkfK(take);
  const biomech::FullBodyPlant plant(m);
  GroundSupport ground(m, plant);
  biomech::EffortRows rows(GroundSupport::kMaxRows, 12);
  const GroundSupport::Foot both_free[2] = {GroundSupport::Foot::kFree, GroundSupport::Foot::kFree};
  Eigen::VectorXd T(plant.num_efforts());
  biomech::KinematicsWorkspace kin(m);
  int loaded = 0, loaded_air = 0, swing = 0, swing_air = 0, double_support = 0;
  double worst_shear = 0;
  std::vector<double> cop;
  for (int f = 0; f < take.num_frames(); ++f) {
    biomech::CalcBodyPoses(m, k.z.row(f).transpose(), &kin);
    biomech::CalcBodyVelocities(m, k.zd.row(f).transpose(), &kin);
    ground.Observe(kin);
    if (take.time[f] < 1) continue;
    for (int s = 0; s < 2; ++s) {
      const FootTruth& ft = take.feet[f][s];
      const bool air = ground.Unmeasured(s) == GroundSupport::Foot::kAir;
      if (ft.force.z() > 0.1 * take.mass * 9.81) ++loaded, loaded_air += air;
      if (ft.force.z() == 0) ++swing, swing_air += air;
    }
    if (!ground.on_ground(0) || !ground.on_ground(1) || take.feet[f][0].force.z() < 50 || take.feet[f][1].force.z() < 50)
      continue;
    ++double_support;
    T.setZero();
    T.tail(12) << Reaction(plant, take, f, 0), Reaction(plant, take, f, 1);
    biomech::CalcBodyPoses(m, take.z.row(f).transpose(), &kin);
    ground.SplitRows(kin, T, both_free, &rows);
    ASSERT_EQ(rows.rows, 8);
    const Eigen::VectorXd res = rows.H.topRows(rows.rows) * T.tail(12) - rows.y.head(rows.rows);
    worst_shear = std::max(worst_shear, res.tail(2).cwiseAbs().maxCoeff());
    for (int s = 0; s < 2; ++s)  // the moment about the contact centre / the load: the COP's offset
      cop.push_back(res.segment<2>(3 * s).norm() / take.feet[f][s].force.z());
  }
  std::sort(cop.begin(), cop.end());
  const double median = cop[cop.size() / 2], p95 = cop[cop.size() * 95 / 100];
  std::printf("loaded foot-frames called in the air: %d of %d; unloaded called in the air: %d of %d (the others "
              "lifting or landing, free); double support %d frames: parallel-force rows' residual %.1e N, centres of "
              "pressure from the contact points' centres: median %.3f m, 95th percentile %.3f m, worst %.3f m\n",
              loaded_air, loaded, swing_air, swing, double_support, worst_shear, median, p95, cop.back());
  EXPECT_LT(loaded_air, 0.01 * loaded);
  EXPECT_GT(swing_air, 0.75 * swing);
  EXPECT_GT(double_support, 500);
  EXPECT_LT(worst_shear, 1e-6);
  EXPECT_LT(median, 0.04);
}

// Plates only on the virtual gait (the pass and half the turn): with the ground-contact model the
// EKF-D keeps track where, told the air by the truth and nothing else, it loses it at the start;
// its efforts beat the EKF-K's and the feet beside the plates carry about their true load.
TEST(FullBodyEkfD, GroundSupportKeepsTrackOnAPlatesOnlyGait) {
  SynthOptions so;
  so.motion = "gait", so.duration = 10, so.seed = 3;
  const Take take = GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  const FullBodyEstimate k = RunFullBodyEkfK(take);
  FullBodyStudyOptions o;
  const FullBodyEstimate d = RunFullBodyEkfD(take, o, &k);
  o.smoother_lag = 2;
  const FullBodyEstimate smoothed = RunFullBodyEkfD(take, o, &k);
  o.smoother_lag = 0;
  o.ground_contact = false;
  const FullBodyEstimate bare = RunFullBodyEkfD(take, o, &k);
  int frames = 0;
  const double fz = UnmeasuredVerticalForceRms(take, d, 0.5, &frames);
  const double ed = SagittalEffortRms(take, d, 0.5), ek = SagittalEffortRms(take, k, 0.5, &d);
  const double es = SagittalEffortRms(take, smoothed, 0.5);
  std::printf("ground contact: kept track %s, sagittal efforts %.3f N·m/kg (smoothed over 2 frames %.3f; EKF-K + ID "
              "%.3f), feet beside the plates %.1f %% BW over %d foot-frames; without: lost at %.2f s (%s)\n",
              d.lost_at < 0 ? "yes" : "no", ed, es, ek, fz, frames, bare.lost_at, bare.lost_coordinate.c_str());
  EXPECT_LT(smoothed.lost_at, 0);
  EXPECT_LT(es, 0.95 * ed);
  EXPECT_LT(d.lost_at, 0);
  EXPECT_GT(frames, 1000);
  EXPECT_LT(ed, 0.8 * ek);
  EXPECT_LT(fz, 12);
  EXPECT_GE(bare.lost_at, 0);
}

}  // namespace
}  // namespace myolive::vlab
