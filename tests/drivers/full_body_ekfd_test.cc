// The full-body EKF-D on the virtual lab's countermovement jump (take-off, flight, landing
// impact) with the paper's sensor noise, against the truth and against the EKF-K with inverse
// dynamics on the same sensors: the full F_k keeps track through the jump with about half the
// EKF-K's error on the sagittal hip, knee and ankle efforts; the simplified F_k loses track at
// take-off, as the 2025 paper found (§4: "the vertical jump can not be successfully
// reconstructed … unless the complete F_k matrix is considered").
#include <gtest/gtest.h>

#include "drivers/virtual_lab/full_body_study.h"
#include "server/models/model_loader.h"

namespace myolive::vlab {
namespace {

TEST(FullBodyEkfD, FullLinearizationReconstructsTheJumpSimplifiedDoesNot) {
  SynthOptions so;
  so.motion = "jump", so.duration = 4, so.seed = 2;
  const Take take = GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  FullBodyStudyOptions o;
  o.ekf.effort_noise = biomech::EkfDEffortNoise::kAccelerations;
  o.ekf.linearization = biomech::EkfDLinearization::kFull;
  const FullBodyEstimate full = RunFullBodyEkfD(take, o), ekf_k = RunFullBodyEkfK(take);
  o.ekf.linearization = biomech::EkfDLinearization::kSimplified;
  const FullBodyEstimate simplified = RunFullBodyEkfD(take, o);
  const double d = SagittalEffortRms(take, full, 0.5), k = SagittalEffortRms(take, ekf_k, 0.5);
  std::printf("jump (take-off 2.3 s): full F kept track: %s, sagittal efforts RMS %.3f N·m/kg (EKF-K + ID %.3f); "
              "simplified F lost track at %.2f s (%s)\n",
              full.lost_at < 0 ? "yes" : "no", d, k, simplified.lost_at, simplified.lost_coordinate.c_str());
  EXPECT_LT(full.lost_at, 0);
  EXPECT_LT(d, 0.6 * k);
  EXPECT_GT(simplified.lost_at, 2.0);  // at take-off, not before
  EXPECT_LT(simplified.lost_at, 2.6);
}

}  // namespace
}  // namespace myolive::vlab
