#include "server/biomech/clinical.h"

#include "server/biomech/body_parameters.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace myolive::biomech {

namespace {

constexpr double kDeg = 180.0 / M_PI;

// Marker `names` (the first the model has) in body b's frame: on b itself, or on a revolute
// child of b (the toes) taken at zero angle.
std::optional<Eigen::Vector3d> MarkerIn(const Model& m, int b, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    const MarkerIndex i = m.FindMarker(n);
    if (i.value < 0) continue;
    const Marker& mk = m.marker(i);
    if (mk.body == b) return mk.p_BM;
    const Body& child = m.bodies[mk.body];
    if (child.parent == b && child.joint == JointType::kRevolute) return child.p_PJ + mk.p_BM;
  }
  return std::nullopt;
}

// Columns X, Y, Z from a primary axis and a secondary direction (Gram–Schmidt). `primary` is
// which column the first vector gives (0 X, 2 Z), the secondary gives Y.
std::optional<Eigen::Matrix3d> Frame(const Eigen::Vector3d& first, int primary, const Eigen::Vector3d& y_dir) {
  if (first.norm() < 1e-6) return std::nullopt;
  const Eigen::Vector3d p = first.normalized();
  Eigen::Vector3d y = y_dir - y_dir.dot(p) * p;
  if (y.norm() < 1e-3 * std::max(1.0, y_dir.norm())) return std::nullopt;
  y.normalize();
  Eigen::Matrix3d R;
  if (primary == 2) R << y.cross(p), y, p;   // X = Y × Z
  else R << p, y, p.cross(y);                // Z = X × Y
  return R;
}

void Set(ClinicalModel* c, int b, const std::optional<Eigen::Matrix3d>& R) {
  if (b < 0 || !R) return;
  c->R_BA[b] = *R;
  c->defined[b] = true;
}

}  // namespace

Eigen::Vector3d CardanYXZ(const Eigen::Matrix3d& R) {
  return {std::atan2(R(0, 2), R(2, 2)), std::asin(std::clamp(-R(1, 2), -1.0, 1.0)),
          std::atan2(R(1, 0), R(1, 1))};
}

Eigen::Vector3d CardanYZX(const Eigen::Matrix3d& R) {
  return {std::atan2(-R(2, 0), R(0, 0)), std::atan2(-R(1, 2), R(1, 1)),
          std::asin(std::clamp(R(1, 0), -1.0, 1.0))};
}

ClinicalModel MakeClinicalModel(const Model& m) {
  ClinicalModel c;
  c.R_BA.assign(m.num_bodies(), Eigen::Matrix3d::Identity());
  c.defined.assign(m.num_bodies(), false);
  c.pelvis = m.FindBody("pelvis").value;
  const char* suffix[2] = {"_r", "_l"};
  for (int s = 0; s < 2; ++s) {
    ClinicalSide& side = c.side[s];
    side.thigh = m.FindBody(std::string("thigh") + suffix[s]).value;
    side.shank = m.FindBody(std::string("shank") + suffix[s]).value;
    side.foot = m.FindBody(std::string("foot") + suffix[s]).value;
    if (c.pelvis < 0 || side.thigh < 0 || side.shank < 0 || side.foot < 0)
      throw std::invalid_argument("clinical variables need bodies pelvis, thigh_r/_l, shank_r/_l, foot_r/_l");
  }
  const double lateral[2] = {-1, 1};  // the lateral direction along Y: right −Y, left +Y
  // Pelvis.
  const auto rasi = MarkerIn(m, c.pelvis, {"RASI", "R.ASIS"}), lasi = MarkerIn(m, c.pelvis, {"LASI", "L.ASIS"});
  const auto rpsi = MarkerIn(m, c.pelvis, {"RPSI", "R.PSIS"}), lpsi = MarkerIn(m, c.pelvis, {"LPSI", "L.PSIS"});
  const auto sacr = MarkerIn(m, c.pelvis, {"SACR", "S2"});
  if (rasi && lasi && ((rpsi && lpsi) || sacr))
    Set(&c, c.pelvis, Frame((*rasi + *lasi) / 2 - (rpsi && lpsi ? (*rpsi + *lpsi) / 2 : *sacr), 0, *lasi - *rasi));
  for (int s = 0; s < 2; ++s) {
    const ClinicalSide& side = c.side[s];
    const bool r = s == 0;
    // Thigh: Z knee centre → hip centre (the thigh's origin), Y from the knee marker.
    const Eigen::Vector3d kjc = m.bodies[side.shank].p_PJ;
    if (const auto kne = MarkerIn(m, side.thigh, {r ? "RKNE" : "LKNE", r ? "RLFE" : "LLFE", r ? "R.Knee" : "L.Knee"}))
      Set(&c, side.thigh, Frame(-kjc, 2, lateral[s] * (*kne - kjc)));
    // Shank: Z ankle centre → knee centre, Y from the ankle marker.
    const Eigen::Vector3d ajc = m.bodies[side.foot].p_PJ;
    if (const auto ank = MarkerIn(m, side.shank, {r ? "RANK" : "LANK", r ? "RLMAL" : "LLMAL", r ? "R.Ankle" : "L.Ankle"}))
      Set(&c, side.shank, Frame(-ajc, 2, lateral[s] * (*ank - ajc)));
    // Foot: X heel → toe (without a heel marker: ankle centre → toe, the foot's origin), Z the
    // body's vertical.
    const auto hee = MarkerIn(m, side.foot, {r ? "RHEE" : "LHEE", r ? "R.Heel" : "L.Heel"});
    const auto toe = MarkerIn(m, side.foot, {r ? "RTOE" : "LTOE", r ? "R.Toe" : "L.Toe"});
    if (toe) Set(&c, side.foot, Frame(*toe - (hee ? *hee : Eigen::Vector3d::Zero()), 0, Eigen::Vector3d::UnitY()));
  }
  return c;
}

std::vector<ClinicalVariable> ClinicalVariables() {
  struct Group {
    const char* id;     // Plug-in Gait's output
    const char* joint;  // for display
    const char* kind;
    const char* unit;
    const char* axis[3][2];  // per component: name and what is positive (empty: none)
  };
  static const Group kGroups[] = {
      {"PelvisAngles", "pelvis", "angle", "deg",
       {{"pelvic tilt", "anterior +"}, {"pelvic obliquity", "up +"}, {"pelvic rotation", "internal +"}}},
      {"HipAngles", "hip", "angle", "deg",
       {{"hip flexion", "flexion +"}, {"hip adduction", "adduction +"}, {"hip rotation", "internal +"}}},
      {"KneeAngles", "knee", "angle", "deg",
       {{"knee flexion", "flexion +"}, {"knee adduction (varus)", "varus +"}, {"knee rotation", "internal +"}}},
      {"AnkleAngles", "ankle", "angle", "deg",
       {{"ankle dorsiflexion", "dorsiflexion +"}, {"ankle inversion", "inversion +"}, {"ankle rotation", "internal +"}}},
      {"FootProgressAngles", "foot progression", "angle", "deg",
       {{"foot tilt", "toe up +"}, {"foot obliquity", "inversion +"}, {"foot progression", "internal (toe-in) +"}}},
      {"HipMoment", "hip", "moment", "N*m/kg",
       {{"hip extensor moment", "extensor +"}, {"hip adduction moment (external)", "adduction +"},
        {"hip rotation moment", "external rotator +"}}},
      {"KneeMoment", "knee", "moment", "N*m/kg",
       {{"knee extensor moment", "extensor +"}, {"knee adduction moment (external)", "adduction +"},
        {"knee rotation moment", "external rotator +"}}},
      {"AnkleMoment", "ankle", "moment", "N*m/kg",
       {{"ankle plantarflexor moment", "plantarflexor +"}, {"ankle adduction moment (external)", "adduction +"},
        {"ankle rotation moment", "external rotator +"}}},
  };
  static const Group kPowers[] = {{"HipPower", "hip", "power", "W/kg", {{"hip power", "generation +"}}},
                                  {"KneePower", "knee", "power", "W/kg", {{"knee power", "generation +"}}},
                                  {"AnklePower", "ankle", "power", "W/kg", {{"ankle power", "generation +"}}}};
  std::vector<ClinicalVariable> v;
  for (const char* side : {"Right", "Left"}) {
    const std::string prefix(1, side[0]);
    auto add = [&](const Group& g, int axis, const char* component) {
      v.push_back({prefix + g.id + component, std::string(side) + " " + g.axis[axis][0], g.unit,
                   std::string(side) + " " + g.joint, g.kind, g.axis[axis][1]});
    };
    for (const Group& g : kGroups)
      for (int a = 0; a < 3; ++a) add(g, a, a == 0 ? "_X" : a == 1 ? "_Y" : "_Z");
    for (const Group& g : kPowers) add(g, 0, "_Z");
  }
  return v;
}

std::vector<std::string> ClinicalNames() {
  std::vector<std::string> names;
  for (const ClinicalVariable& c : ClinicalVariables()) names.push_back(c.id);
  return names;
}

std::vector<std::string> ClinicalUnits() {
  std::vector<std::string> units;
  for (const ClinicalVariable& c : ClinicalVariables()) units.push_back(c.unit);
  return units;
}

void CalcClinical(const Model& model, const ClinicalModel& c, const KinematicsWorkspace& kin,
                  const DynamicsWorkspace* dyn, double mass, Eigen::Ref<Eigen::VectorXd> out) {
  if (mass <= 0) mass = TotalMass(model);
  const Eigen::Matrix3d pelvis = AnatomicalFrame(c, kin, c.pelvis);
  // Progression frame: the lab's horizontal axis nearest the pelvis's anterior direction.
  const Eigen::Vector3d fwd = pelvis.col(0);
  Eigen::Vector3d px = std::abs(fwd.x()) >= std::abs(fwd.y()) ? Eigen::Vector3d(fwd.x() > 0 ? 1 : -1, 0, 0)
                                                              : Eigen::Vector3d(0, fwd.y() > 0 ? 1 : -1, 0);
  Eigen::Matrix3d progression;
  progression << px, Eigen::Vector3d::UnitZ().cross(px), Eigen::Vector3d::UnitZ();
  for (int s = 0; s < 2; ++s) {
    const ClinicalSide& side = c.side[s];
    auto o = out.segment<kClinicalPerSide>(s * kClinicalPerSide);
    const double m = s == 0 ? 1 : -1;  // the per-side sign of the Y and Z components
    const Eigen::Matrix3d thigh = AnatomicalFrame(c, kin, side.thigh);
    const Eigen::Matrix3d shank = AnatomicalFrame(c, kin, side.shank);
    const Eigen::Matrix3d tibia = shank * Eigen::AngleAxisd(-side.tibial_torsion, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d foot = AnatomicalFrame(c, kin, side.foot);
    auto angles = [&](int at, const Eigen::Vector3d& abc, double flexion_sign, double y_sign) {
      o[at] = flexion_sign * abc[0] * kDeg;
      o[at + 1] = y_sign * abc[1] * kDeg;
      o[at + 2] = m * abc[2] * kDeg;
    };
    angles(kPelvisAngles, CardanYXZ(progression.transpose() * pelvis), 1, -m);
    angles(kHipAngles, CardanYXZ(pelvis.transpose() * thigh), -1, m);
    angles(kKneeAngles, CardanYXZ(thigh.transpose() * tibia), 1, m);
    angles(kAnkleAngles, CardanYZX(shank.transpose() * foot), -1, m);
    angles(kFootProgressAngles, CardanYXZ(progression.transpose() * foot), -1, m);
    const int prox[3] = {c.pelvis, side.thigh, side.shank}, dist[3] = {side.thigh, side.shank, side.foot};
    const Eigen::Matrix3d* dist_frame[3] = {&thigh, &tibia, &foot};
    const Eigen::Matrix3d* prox_frame[3] = {&pelvis, &thigh, &tibia};
    const double sagittal[3] = {1, -1, 1};  // hip and ankle +M_y, knee −M_y
    for (int j = 0; j < 3; ++j) {
      const int at = kHipMoment + 3 * j;
      if (!dyn) {
        o.segment<3>(at).setConstant(NAN);
        o[kHipPower + j] = NAN;
        continue;
      }
      const Eigen::Vector3d& n_W = dyn->n_WJ[dist[j]];
      Eigen::Matrix3d axes;
      switch (c.moment_frame) {
        case MomentFrame::kDistal: axes = *dist_frame[j]; break;
        case MomentFrame::kProximal: axes = *prox_frame[j]; break;
        case MomentFrame::kGlobal: axes = progression; break;
        case MomentFrame::kJcs: {  // columns e2 (floating), e1, e3: projections, not components
          const Eigen::Vector3d e1 = prox_frame[j]->col(1), e3 = dist_frame[j]->col(2);
          axes << e1.cross(e3).normalized(), e1, e3;
          break;
        }
      }
      const Eigen::Vector3d M = axes.transpose() * n_W / mass;
      o[at] = sagittal[j] * M.y();
      o[at + 1] = -m * M.x();
      o[at + 2] = -m * M.z();
      o[kHipPower + j] = n_W.dot(kin.w_WB[dist[j]] - kin.w_WB[prox[j]]) / mass;
    }
  }
}

std::array<double, 4> AxialRotationsToPelvis(const ClinicalModel& c, const KinematicsWorkspace& kin) {
  const Eigen::Matrix3d& pelvis = kin.R_WB[c.pelvis];
  std::array<double, 4> r{};
  for (int s = 0; s < 2; ++s) {
    const double m = s == 0 ? 1 : -1;
    r[2 * s] = m * CardanYXZ(pelvis.transpose() * kin.R_WB[c.side[s].thigh])[2] * kDeg;
    r[2 * s + 1] = m * CardanYXZ(pelvis.transpose() * kin.R_WB[c.side[s].shank])[2] * kDeg;
  }
  return r;
}

}  // namespace myolive::biomech
