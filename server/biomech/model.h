// The constant part of the musculoskeletal model: topology, scaled geometry, body-segment
// parameters and the marker protocol in use. Built once (server/models validates and builds it
// from a model file); everything per frame lives in workspaces. See notation.h.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products everywhere
#include <array>
#include <string>
#include <vector>

#include "server/biomech/notation.h"

namespace myolive::biomech {

// Distinct index types keep body, marker and coordinate indices apart: an index is made
// explicitly (BodyIndex(3)) and one kind is never assigned to another, while it reads as the
// plain int it holds (bodies[marker.body], first_dof + 2). -1: none.
template <class Tag>
struct Index {
  int value = -1;
  constexpr explicit Index(int v = -1) : value(v) {}
  constexpr operator int() const { return value; }
  constexpr bool valid() const { return value >= 0; }
};
using BodyIndex = Index<struct BodyTag>;
using MarkerIndex = Index<struct MarkerTag>;
using DofIndex = Index<struct DofTag>;

enum class JointType { kFree, kSpherical, kUniversal, kRevolute };

constexpr int NumCoordinates(JointType t) {
  switch (t) {
    case JointType::kFree: return 6;
    case JointType::kSpherical: return 3;
    case JointType::kUniversal: return 2;
    case JointType::kRevolute: return 1;
  }
  return 0;
}
// Free and spherical joints use absolute angles: the body's orientation does not follow its
// parent's. Universal and revolute joints are relative to the parent.
constexpr bool HasAbsoluteOrientation(JointType t) {
  return t == JointType::kFree || t == JointType::kSpherical;
}

// Scale factor acting on one local axis: the mean of up to 4 independent factors (Table 2).
struct ScaleAxis {
  std::array<int, 4> factor{};  // 0-based indices into k
  int count = 0;
};

struct Shape {
  enum class Kind { kNone, kCapsule, kEllipsoid } kind = Kind::kNone;
  Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();
  double radius = 0;
  Eigen::Vector3d radii = Eigen::Vector3d::Zero();
};

struct Body {
  std::string name, label, joint_name;
  BodyIndex parent;  // invalid: attached to the world
  JointType joint = JointType::kSpherical;
  Eigen::Vector3d p_PJ_ref = Eigen::Vector3d::Zero();  // unscaled, parent frame
  Eigen::Vector3d p_PJ = Eigen::Vector3d::Zero();      // scaled by the parent's factors
  std::array<Eigen::Vector3d, 2> axis{Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
  // Its coordinates z[first_dof, first_dof + num_dofs): plain ints, as Eigen's operator() takes
  // any other index type for a list of indices.
  int first_dof = 0, num_dofs = 0;
  double mass_ref = 0, mass = 0;
  Eigen::Vector3d p_BG_ref = Eigen::Vector3d::Zero(), p_BG = Eigen::Vector3d::Zero();
  Eigen::Matrix3d I_BG_ref = Eigen::Matrix3d::Zero(), I_BG = Eigen::Matrix3d::Zero();
  std::array<ScaleAxis, 3> scale{};  // empty (count 0) when the model has no scale factors
  Shape shape;
};

struct Marker {
  std::string name, landmark;
  BodyIndex body;
  Eigen::Vector3d p_BM_ref = Eigen::Vector3d::Zero();  // unscaled, from the protocol
  Eigen::Vector3d p_BM = Eigen::Vector3d::Zero();      // scaled (and adjusted after scaling)
  double sigma = 0;                                    // 0: the filter's default
  bool placement_free = false;  // a wand marker: not in the labeled scale fit (model.proto)
};

struct ForcePlate {
  std::string name;
  std::array<Eigen::Vector3d, 4> corners;  // lab frame, C3D order
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // moments are measured about it, lab frame
  // A load measured per foot (OpenSim's per-foot ground reactions, ExternalLoads): applied to
  // model.feet[foot] as it is, never assigned by the centre of pressure. -1: a plate.
  int foot = -1;
};

// A cubic spline y(x) through knots, with OpenSim's SimmSpline end conditions (the spline's
// third derivative on the first and last interval equals that of the cubic through the first and
// last four knots; three knots: a parabola; two: a line). Linear beyond the knots.
struct CubicSpline {
  std::vector<double> x, a, b, c, d;  // on [x_i, x_i+1]: a + b t + c t² + d t³, t = x − x_i
  double Value(double at) const;
  double Derivative(double at) const;
};
// Throws std::invalid_argument unless x is strictly increasing, the sizes match and ≥ 1 knot.
CubicSpline MakeCubicSpline(const std::vector<double>& x, const std::vector<double>& y);

// A point of a muscle path. Fixed, conditional (in the path only while the flexion angle θ of
// the proximal joint of `joint_body` is within [range_min, range_max]) or moving (its location
// follows splines of θ). θ: the rotation of the child relative to its parent about the parent's
// −y axis (MuscleFlexionAngle).
struct MusclePoint {
  BodyIndex body;
  Eigen::Vector3d p_B_ref = Eigen::Vector3d::Zero(), p_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // the body's factors (moving points)
  BodyIndex joint_body;  // invalid: a fixed point
  bool conditional = false;
  double range_min = 0, range_max = 0;
  bool moving = false;
  std::array<CubicSpline, 3> spline;  // unscaled x, y, z of θ (moving points)
};

struct Muscle {
  std::string name;
  double max_force = 0;  // F⁰, N
  int first_point = 0, num_points = 0;  // into Model::muscle_points
};

struct Model {
  std::string name, version, protocol;
  std::vector<Body> bodies;  // parents before children
  std::vector<Marker> markers;
  std::vector<ForcePlate> force_plates;
  std::vector<Muscle> muscles;
  std::vector<MusclePoint> muscle_points;
  std::vector<int> actuated_efforts;  // components of T (laid out like z) the muscles must supply
  std::vector<BodyIndex> feet;  // bodies receiving the plates' ground reactions
  std::vector<std::string> dof_names;
  std::vector<BodyIndex> dof_body;  // body owning each coordinate
  int num_dofs = 0;
  int num_scale_factors = 0;
  Eigen::VectorXd k;  // scale factors currently applied (all 1: the reference model)
  Eigen::Vector3d gravity{0, 0, -9.81};

  int num_markers() const { return static_cast<int>(markers.size()); }
  int num_muscles() const { return static_cast<int>(muscles.size()); }
  int num_bodies() const { return static_cast<int>(bodies.size()); }
  const Body& body(BodyIndex b) const { return bodies[b.value]; }
  const Marker& marker(MarkerIndex m) const { return markers[m.value]; }
  BodyIndex FindBody(const std::string& name) const;      // invalid index if absent
  MarkerIndex FindMarker(const std::string& name) const;  // invalid index if absent
  DofIndex FindDof(const std::string& name) const;        // invalid index if absent
};

// Value of scale axis `a` for factors k: the mean of its independent factors (1 if none).
double ScaleValue(const ScaleAxis& a, const Eigen::VectorXd& k);
// diag(k_x, k_y, k_z) of body b as a vector.
Eigen::Vector3d BodyScale(const Body& b, const Eigen::VectorXd& k);

// A foot's points on the ground in its own frame (scaled model, origin at the ankle): the heel,
// under and behind the ankle on the sole, and the ball — the toes' joint (0.1 of the foot's
// length ahead, on the sole, for a foot without toes). The virtual lab's feet touch the ground
// there; the gait events follow their speeds.
constexpr double kSoleDepth = 0.075;  // m, the sole below the ankle in the reference model (× the foot's z factor)
struct FootContact {
  Eigen::Vector3d heel, ball;
};
FootContact FootContactPoints(const Model& model, int foot);

// Scales joint, marker and muscle-point locations from their reference values (section 2.2.3):
// p_PJ = diag(k_P) p_PJ_ref with the parent's factors, p_BM = diag(k_B) p_BM_ref (muscle points
// alike, section 2.4).
// Requires k.size() == num_scale_factors. Does not allocate.
void ApplyScaleFactors(const Eigen::VectorXd& k, Model* model);

}  // namespace myolive::biomech
