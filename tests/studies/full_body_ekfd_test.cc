// The full-body EKF-D on the virtual lab's countermovement jump (take-off, flight, landing
// impact) with the paper's sensor noise, against the truth and against the EKF-K with inverse
// dynamics on the same sensors. With the study's priors the full F_k keeps track through the
// jump with about half the EKF-K's error on the sagittal hip, knee and ankle efforts. Without the
// prior on the feet's roll, the full F_k still keeps track but the simplified one loses it at
// take-off, as the 2025 paper found (§4: "the vertical jump can not be successfully
// reconstructed … unless the complete F_k matrix is considered"); over 10 seeds of 7 s: full
// 10/10, simplified 0/10 (with the roll prior: 10/10 and 7/10).
#include <gtest/gtest.h>

#include <cmath>

#include <stdexcept>

#include "studies/full_body_study.h"
#include "server/biomech/full_body_plant.h"
#include "server/models/model_loader.h"

namespace myolive::vlab {
namespace {

TEST(FullBodyEkfD, FullLinearizationReconstructsTheJump) {
  SynthOptions so;
  so.motion = "jump", so.duration = 4, so.seed = 3;
  const Take take = GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  FullBodyStudyOptions o;
  o.ekf.effort_noise = biomech::EkfDEffortNoise::kAccelerations;
  o.ekf.linearization = biomech::EkfDLinearization::kFull;
  const FullBodyEstimate full = RunFullBodyEkfD(take, o), ekf_k = RunFullBodyEkfK(take);
  const double d = SagittalEffortRms(take, full, 0.5), k = SagittalEffortRms(take, ekf_k, 0.5);
  o.priors.sigma2_foot_roll = 0;
  const FullBodyEstimate full_no_roll = RunFullBodyEkfD(take, o);
  o.ekf.linearization = biomech::EkfDLinearization::kSimplified;
  const FullBodyEstimate simplified_no_roll = RunFullBodyEkfD(take, o);
  std::printf("jump (take-off 2.3 s): full F kept track: %s, sagittal efforts RMS %.3f N·m/kg (EKF-K + ID %.3f); "
              "without the feet's roll prior: full F kept track: %s, simplified F lost track at %.2f s (%s)\n",
              full.lost_at < 0 ? "yes" : "no", d, k, full_no_roll.lost_at < 0 ? "yes" : "no",
              simplified_no_roll.lost_at, simplified_no_roll.lost_coordinate.c_str());
  EXPECT_LT(full.lost_at, 0);
  EXPECT_LT(d, 0.6 * k);
  EXPECT_LT(full_no_roll.lost_at, 0);
  EXPECT_GT(simplified_no_roll.lost_at, 2.0);  // at take-off, not before
  EXPECT_LT(simplified_no_roll.lost_at, 2.6);
}

// The prediction on two threads (the helper computing Q_k and integrating the state while the
// caller propagates P) performs the same operations on disjoint data: the same efforts to the
// bit, frame by frame through a jump, for the full and the simplified F.
TEST(FullBodyEkfD, TwoThreadsGiveTheSameEstimateToTheBit) {
  SynthOptions so;
  so.motion = "jump", so.duration = 2.5, so.seed = 4;
  const Take take = GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  for (auto lin : {biomech::EkfDLinearization::kFull, biomech::EkfDLinearization::kSimplified}) {
    FullBodyStudyOptions o;
    o.ekf.effort_noise = biomech::EkfDEffortNoise::kAccelerations;
    o.ekf.linearization = lin;
    const FullBodyEstimate one = RunFullBodyEkfD(take, o);
    o.ekf.threads = 2;
    const FullBodyEstimate two = RunFullBodyEkfD(take, o);
    ASSERT_GT(one.frames, 200);
    EXPECT_EQ(one.frames, two.frames);
    EXPECT_EQ(one.lost_at, two.lost_at);
    ASSERT_EQ(one.T.rows(), two.T.rows());
    int differing = 0;
    for (int i = 0; i < one.T.size(); ++i)
      if (!(one.T.data()[i] == two.T.data()[i]) && !(std::isnan(one.T.data()[i]) && std::isnan(two.T.data()[i])))
        ++differing;
    std::printf("%s F: %d frames, %d of %d efforts differ between one and two threads (%.0f / %.0f µs per frame, wall)\n",
                biomech::ToString(lin).c_str(), one.frames, differing, static_cast<int>(one.T.size()),
                1e6 * one.cpu_seconds / one.frames, 1e6 * two.cpu_seconds / two.frames);
    EXPECT_EQ(differing, 0);
  }
}

// Predict(y) then Correct(r) — the markers' part of the correction formed during the prediction,
// on the helper, which after Correct linearizes ahead — against Predict() then Correct(y, r) on
// one thread: the same state and covariance to the bit, frame by frame.
TEST(FullBodyEkfD, MarkersGivenToThePredictionGiveTheSameCorrection) {
  SynthOptions so;
  so.motion = "jump", so.duration = 1, so.seed = 5;
  const Take take = GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  const biomech::Model& m = take.model;
  // A plant each: the two-thread filter's is busy on its helper after a correction.
  const biomech::FullBodyPriors priors = biomech::FullBodyPriors::Recommended();
  const biomech::FullBodyPlant plant(m, priors), plant2(m, priors);
  for (auto lin : {biomech::EkfDLinearization::kFull, biomech::EkfDLinearization::kSimplified}) {
    biomech::EkfDOptions o = biomech::FullBodyEkfDOptions(m, so.rate);
    o.linearization = lin;
    biomech::EkfD one(plant, o);
    o.threads = 2;
    biomech::EkfD two(plant2, o);
    const int nz = m.num_dofs, nj = nz - 6;
    Eigen::VectorXd T0(plant.num_efforts()), r(12), y = Eigen::VectorXd::Zero(plant.num_marker_coordinates());
    auto plates = [&](int k) {
      const Eigen::VectorXd z = take.z.row(k).transpose();
      for (int s = 0; s < 2; ++s) {
        const FootTruth& ft = take.feet[k][s];
        r.segment<3>(6 * s) = ft.force;
        r.segment<3>(6 * s + 3) =
            plant.ReactionMoment(z, s, ft.force, ft.cop.cross(ft.force) + Eigen::Vector3d(0, 0, ft.free_moment));
      }
    };
    plates(0);
    T0 << take.T.row(0).tail(nj).transpose(), r;
    Eigen::VectorXd p0(2 * nz + plant.num_efforts());
    p0 << Eigen::VectorXd::Constant(nz, 1e-6), Eigen::VectorXd::Constant(nz, 1e-4),
        Eigen::VectorXd::Constant(plant.num_efforts(), 1e-6);
    for (auto* f : {&one, &two}) f->Initialize(take.z.row(0).transpose(), take.zd.row(0).transpose(), T0, p0);
    EXPECT_THROW(two.Correct(r), std::logic_error);  // no Predict(y) before
    int x_differ = 0, P_differ = 0;
    for (int k = 1; k < take.num_frames(); ++k) {
      plates(k);
      y.head(take.markers.xyz.cols()) = take.markers.xyz.row(k).transpose();
      one.Predict();
      ASSERT_TRUE(one.Correct(y, r));
      two.Predict(y);
      ASSERT_TRUE(two.Correct(r));
      x_differ += (one.x().array() != two.x().array()).count();
      P_differ += (one.P().array() != two.P().array()).count();
    }
    EXPECT_THROW(two.Correct(r), std::logic_error);  // once per prediction
    // A second correction without a prediction (the helper's linearization ahead cancelled, as
    // by Initialize), then a restart.
    ASSERT_TRUE(one.Correct(y, r));
    ASSERT_TRUE(two.Correct(y, r));
    x_differ += (one.x().array() != two.x().array()).count();
    for (auto* f : {&one, &two}) f->Initialize(take.z.row(0).transpose(), take.zd.row(0).transpose(), T0, p0);
    one.Predict();
    two.Predict();
    x_differ += (one.x().array() != two.x().array()).count();
    P_differ += (one.P().array() != two.P().array()).count();
    std::printf("%s F, %d frames: %d state and %d covariance entries differ\n", biomech::ToString(lin).c_str(),
                take.num_frames() - 1, x_differ, P_differ);
    EXPECT_EQ(x_differ, 0);
    EXPECT_EQ(P_differ, 0);
  }
}

}  // namespace
}  // namespace myolive::vlab
