// The full-body EKF-D (server/biomech/full_body_plant.h) on a virtual-lab take against the
// truth, and the EKF-K with inverse dynamics (the tracker, labeled markers, the subject's model)
// on the same sensors: the joint efforts' errors, how long the EKF-D keeps track, its cost.
//
// The EKF-D's measured efforts are each foot's ground force and moment about the ankle
// (ReactionMoment at the predicted pose): from the plate under the foot; zero
// for a foot in the air; for a loaded foot on the floor unmeasured (NaN) unless `all_feet`
// (an instrumented floor: the truth's reaction, which is what the 2025 paper's jump has — both
// feet on plates throughout). It starts from the truth at `start` (z, ż, efforts; variances
// 1e-6, 1e-4 and 1e-6 in SI units). With `ground_contact` (plates only) a foot beside the
// plates is GroundSupport's, from the EKF-K's run on the same markers (given as `kinematics`):
// the air told from its kinematics instead of the truth, the free feet measured as its inverse
// dynamics' residual (`residual_rows`), the split of an unmeasured double support modelled.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "drivers/virtual_lab/virtual_lab.h"
#include "server/biomech/ekf_d.h"
#include "server/biomech/full_body_plant.h"

namespace myolive::vlab {

struct FullBodyStudyOptions {
  // dt from the take; sigma_t / sigma_plate from biomech::FullBodyEkfDOptions (Table 4) unless
  // sized for the model.
  biomech::EkfDOptions ekf = biomech::FullBodyEkfDChoices();
  biomech::FullBodyPriors priors = biomech::FullBodyPriors::Recommended();  // σ_marker from ekf
  bool all_feet = false;
  int smoother_lag = 0;  // > 0: efforts and reactions from a fixed-lag smoother over that many frames
  bool ground_contact = true;
  bool residual_rows = true;  // with ground_contact: the free feet's wrenches measured as the EKF-K's residual  // plates only, given the EKF-K's run: GroundSupport (else the truth tells the air)
  double start = 0;          // s
  double lost_tolerance = 0.5;  // RMS over the coordinates off the truth (rad or m): lost track
};

struct FullBodyEstimate {
  Eigen::MatrixXd T;       // frames × 46 joint efforts (NaN before start or after losing track)
  Eigen::MatrixXd z, zd;   // frames × n_z (NaN where untracked)
  Eigen::MatrixXd residual;  // EKF-K: frames × 6, the inverse dynamics' root residual (force, moment about the pelvis origin)
  Eigen::MatrixXd reactions;  // EKF-D: frames × 6 per foot (force, moment about the ankle)
  double lost_at = -1;     // s, −1 if it kept track
  std::string lost_coordinate;  // the one furthest off then
  double cpu_seconds = 0;  // the filter alone
  int frames = 0;          // filtered
};

FullBodyEstimate RunFullBodyEkfD(const Take& take, const FullBodyStudyOptions& o,
                                 const FullBodyEstimate* kinematics = nullptr);
// The tracker (EKF-K, Table 4: σ_a = 100, σ_s = 10 mm) with inverse dynamics and the plates.
FullBodyEstimate RunFullBodyEkfK(const Take& take);

// RMS over frames from `from` s where e has values (and `same_frames_as`, if given) of the
// sagittal efforts of hips, knees and ankles (the *_beta coordinates of thighs, shanks, feet),
// N·m per kg.
// The vertical ground force of the feet on the floor beside the plates (the truth loaded, no
// plate) against the truth's: RMS over those frames from `from` s in % of body weight, and
// how many frames.
double UnmeasuredVerticalForceRms(const Take& take, const FullBodyEstimate& e, double from, int* frames = nullptr);

double SagittalEffortRms(const Take& take, const FullBodyEstimate& e, double from,
                         const FullBodyEstimate* same_frames_as = nullptr);

}  // namespace myolive::vlab
