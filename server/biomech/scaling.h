// Model scaling (2023 paper Eq. 6): Levenberg–Marquardt over the coordinates z and the
// independent scale factors k, with the exact Jacobian [∂m/∂z ∂m/∂k], then the markers' local
// coordinates adjusted so that virtual and measured markers coincide (§2.2.4).
//
// Our own LM on the normal equations (69 unknowns: JᵀJ is 69×69, one Cholesky per step) rather
// than Eigen's unsupported MINPACK port: it needs the same exact Jacobian, takes the weak priors
// below as extra rows, and is faster at this size (QR of a 125×69 Jacobian per step there).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "server/biomech/joint_centres.h"
#include "server/biomech/kinematics.h"
#include "server/biomech/model.h"

namespace myolive::biomech {

struct ScalingOptions {
  bool solve_scale = true;         // false: positions only (a reboot, or stored factors)
  double max_rms = 0.02;           // m: a valid solution fits the markers better than this…
  double max_marker = 0.045;       // m: …and no marker worse than this (catches swapped labels)
  double k_min = 0.5, k_max = 2.0;  // plausible factors
  double k_prior_sigma = 0.3;      // weak prior k_i ~ N(k0_i, σ²), in units of the factor
  double z_prior_sigma = 3.0;      // weak prior on rotational coordinates, rad
  // A static trial's known pose (standing, knees straight, feet forward): the rotation of every
  // spherical joint of the legs (between the root and model.feet) relative to its parent
  // ~ N(0, σ²), σ per angle (α about x, β about y: flexion, γ
  // about z: axial), rad (0: off). Strong where markers leave a rotation undetermined (a
  // segment's axial rotation with wand markers left out of the fit). A walking calibration uses
  // α and γ only.
  Eigen::Vector3d joint_prior_sigma = Eigen::Vector3d::Zero();
  // Anatomical joint centres (PlugInGaitJointCentres) the bodies' origins should meet, fitted
  // like markers; their residual is reported apart (ScalingResult::joint_centre_rms).
  std::vector<JointCentreTarget> joint_centres;
  // Their rows' scale against a marker's (5: σ 2 mm against 10): the model's joint centres meet
  // them; the markers' adjustment takes up the rest.
  double joint_centre_weight = 5;
  int max_iterations = 40;
};

enum class ScalingStatus { kConverged, kIterationLimit, kResidualTooLarge, kImplausibleScale,
                           kTooFewMarkers };
const char* ToString(ScalingStatus s);

struct ScalingResult {
  ScalingStatus status = ScalingStatus::kTooFewMarkers;
  Eigen::VectorXd z, k;
  double rms = 0;         // m, over the visible markers
  double worst_marker = 0;  // m
  int worst_marker_index = -1;
  double joint_centre_rms = 0;  // m, over ScalingOptions::joint_centres
  int iterations = 0;
  bool ok() const { return status == ScalingStatus::kConverged; }
};

// y: measured markers (3·n_m, NaN missing). With solve_scale, `reference` is the model with
// reference (unscaled) geometry and k0 the starting factors; without, it is the scaled (and
// adjusted) model used as it is. Returns the solution; the model is not changed.
ScalingResult SolveScaling(const Model& reference, const Eigen::Ref<const Eigen::VectorXd>& y,
                           const Eigen::Ref<const Eigen::VectorXd>& z0,
                           const Eigen::Ref<const Eigen::VectorXd>& k0,
                           const ScalingOptions& options = {});

// Sets p_BM of every visible marker so that h(z) reproduces y exactly at pose z (the model must
// already be scaled). Missing markers keep their scaled local coordinates.
void AdjustMarkers(const Eigen::Ref<const Eigen::VectorXd>& z,
                   const Eigen::Ref<const Eigen::VectorXd>& y, Model* model);

}  // namespace myolive::biomech
