// Prescribed motions of the full model for the virtual lab: smooth (C2) coordinate trajectories
// z(t) that start in the reference pose, with feet placed on the floor by leg inverse
// kinematics, and the feet's contact with the ground. See README "Virtual lab".
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>

#include "server/biomech/model.h"

namespace myolive::vlab {

enum class MotionKind { kSquat, kGait, kJump, kTreadmill };
MotionKind ParseMotion(const std::string& name);  // throws std::invalid_argument

// Which feet touch the ground and how the ground reaction is shared (model.feet order: the
// first foot is the right one). weight sums to 1 when any foot touches; 0 in flight.
struct Contact {
  std::array<bool, 2> on_ground{};
  std::array<double, 2> weight{};
  bool turning = false;  // the gait's turn on the spot: both feet loaded and turning with the body
};

class Motion {
 public:
  virtual ~Motion() = default;
  virtual void Pose(double t, Eigen::VectorXd* z) const = 0;
  virtual Contact ContactAt(double t) const = 0;
  // The velocity of the ground under the feet (lab): a treadmill's belts; zero on the floor.
  virtual Eigen::Vector3d GroundVelocity(double /*t*/) const { return Eigen::Vector3d::Zero(); }
};

// `model` must be scaled (its geometry sets step lengths and leg reach). Holds a reference.
std::unique_ptr<Motion> MakeMotion(MotionKind kind, const biomech::Model& model);

using biomech::FootContact;
using biomech::FootContactPoints;
using biomech::kSoleDepth;
// The gait's heel strike: the heel lands moving and slides to rest over kHeelSlide s; its toe-off:
// the toes roll about their tips, kToeLength (× the foot's x scale) ahead of their joint.
constexpr double kHeelSlide = 0.05, kToeLength = 0.05;
// The reference pose is held for this long, then blended into the motion by this time.
constexpr double kHoldEnd = 0.5, kBlendEnd = 1.5;

// The stencil that differentiates poses: step and half-width.
constexpr double kStencilStep = 1e-3;
constexpr double kStencilHalfWidth = 3 * kStencilStep;

// ż and z̈ by 6th-order central differences (step kStencilStep) of the C2 pose function: within
// one smooth piece exact to ~1e-9 (roundoff); a stencil straddling a knot of a piecewise
// quintic, where z⃛ jumps, errs by O(h·Δz⃛), which the feet's ground reaction absorbs (flight
// stays clear of knots). At rest while the reference pose is held at the start.
void PoseDerivatives(const Motion& m, double t, Eigen::VectorXd* z, Eigen::VectorXd* zd,
                     Eigen::VectorXd* zdd);

// Quintic smoothstep on [0, 1] (zero first and second derivatives at both ends), clamped.
double SmoothStep(double u);

}  // namespace myolive::vlab
