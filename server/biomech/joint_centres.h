// Anatomical joint centres from markers, as Plug-in Gait places them (Davis et al. 1991 for the
// hip; the "chord function" for the knee and ankle), for calibrating a model on a labeled frame:
// the scaling fit then matches the model's joint centres to them (ScalingOptions::joint_centres).
//
//   hip   in the pelvis frame (origin mid-ASIS, Y RASI→LASI, X anterior in the plane of the ASIS
//         and the PSIS' midpoint, Z up), right side (Y negated on the left):
//           C = 0.115 L − 0.0153,  θ = 0.5,  β = 0.314,  a = ASIS–trochanter distance + r
//           X = C cos θ sin β − a cos β,  Y = C sin θ − D/2,  Z = −C cos θ cos β − a sin β
//         L leg length, D inter-ASIS distance (measured, or between the markers), r the marker
//         radius; a from the measured ASIS–trochanter distance or 0.1288 L − 0.04856.
//   knee  the point J in the plane of the hip centre H, the knee marker K and the thigh wand T,
//         at d = knee width / 2 + r from K, with the angle H–J–K right (J on the far side of
//         the line H K from T); the ankle likewise from the knee centre, the ankle marker and the
//         tibia wand, d = ankle width / 2 + r.
// All in metres.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

// Subject measurements (metres; 0: not measured), per side [right, left].
struct SubjectMeasurements {
  std::array<double, 2> leg_length{}, knee_width{}, ankle_width{}, asis_trochanter{};
  double inter_asis = 0;
  double marker_radius = 0.007;  // Plug-in Gait's default 14-mm markers
  // Without a static trial, the wands are the only record of the knee's and ankle's axes
  // (Plug-in Gait has them placed in the plane of the proximal centre, the lateral marker and
  // the axis): then a knee or ankle without its width takes the scaled model's distance from the
  // lateral marker to the joint centre, and a hip without the leg length the first fit's
  // ASIS → knee → ankle centres for it. Only for a marker set with Plug-in Gait's wands.
  bool wand_plane = false;
};

struct JointCentreTarget {
  BodyIndex body;  // the body whose origin (proximal joint centre) the target is
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
};

// Right hip centre for `right` true, in the pelvis frame described above (origin mid-ASIS).
Eigen::Vector3d DavisHipCentre(double leg_length, double inter_asis, double asis_trochanter,
                               double marker_radius, bool right);

// The chord function: J with |J − K| = d, (H − J)·(K − J) = 0, in the plane of H, K, T, on the
// side of the line H K away from T. Empty when the points are degenerate or d ≥ |H − K|.
std::optional<Eigen::Vector3d> ChordJointCentre(const Eigen::Vector3d& H, const Eigen::Vector3d& K,
                                                const Eigen::Vector3d& T, double d);

// Targets for the hips, knees and ankles of the default model's bodies (thigh_r, shank_r,
// foot_r, …) from the labeled markers y (3·n_m, NaN missing) of a Plug-in Gait protocol
// (RASI, LASI, RPSI, LPSI or SACR, RTHI, RKNE, RTIB, RANK, …): a hip needs the pelvis markers and
// the measured leg length (a regression is no better than the model's own joint without the
// measurement it was built on), a knee its hip, the knee marker,
// the thigh wand and the knee width, an ankle its knee, the ankle marker, the tibia wand and the
// ankle width. What cannot be computed is left out.
// With SubjectMeasurements::wand_plane, `fit` holds the poses of a preliminary fit of `model`
// (scaled) to y: what stands in for the missing measurements.
std::vector<JointCentreTarget> PlugInGaitJointCentres(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& y,
                                                      const SubjectMeasurements& m,
                                                      const KinematicsWorkspace* fit = nullptr);

}  // namespace myolive::biomech
