#include "server/biomech/joint_centres.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

namespace myolive::biomech {

Eigen::Vector3d DavisHipCentre(double L, double D, double asis_trochanter, double r, bool right) {
  const double theta = 0.5, beta = 0.314;
  const double C = 0.115 * L - 0.0153;
  const double a = (asis_trochanter > 0 ? asis_trochanter : 0.1288 * L - 0.04856) + r;
  const double y = C * std::sin(theta) - D / 2;
  return {C * std::cos(theta) * std::sin(beta) - a * std::cos(beta), right ? y : -y,
          -C * std::cos(theta) * std::cos(beta) - a * std::sin(beta)};
}

std::optional<Eigen::Vector3d> ChordJointCentre(const Eigen::Vector3d& H, const Eigen::Vector3d& K,
                                                const Eigen::Vector3d& T, double d) {
  const Eigen::Vector3d hk = H - K;
  const double L = hk.norm();
  Eigen::Vector3d n = (T - H).cross(K - H);
  if (!(L > 1e-6) || !(d > 0) || d >= L || n.norm() < 1e-9) return std::nullopt;
  n.normalize();
  const Eigen::Vector3d u = hk / L, v = n.cross(u);  // in the plane, ⊥ u
  const double c = d / L, s = std::sqrt(1 - c * c);
  const double side = (T - K).dot(v) > 0 ? -1 : 1;  // away from the wand
  return K + d * (c * u + side * s * v);
}

namespace {

std::optional<Eigen::Vector3d> Seen(const Model& m, const Eigen::Ref<const Eigen::VectorXd>& y, const std::string& name) {
  const MarkerIndex i = m.FindMarker(name);
  if (i.value < 0) return std::nullopt;
  const Eigen::Vector3d p = y.segment<3>(3 * i.value);
  if (!p.allFinite()) return std::nullopt;
  return p;
}

}  // namespace

std::vector<JointCentreTarget> PlugInGaitJointCentres(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& y,
                                                      const SubjectMeasurements& m, const KinematicsWorkspace* fit) {
  // Stand-ins only for a marker set with Plug-in Gait's wands (its convention is what they rest on).
  const bool stand_in = m.wand_plane && fit && (model.FindMarker("RTHI").value >= 0 || model.FindMarker("LTHI").value >= 0);
  // The scaled model's distance from a lateral marker to the joint centre (body b's origin).
  auto model_half_width = [&](const std::string& marker, int b) {
    const MarkerIndex i = model.FindMarker(marker);
    return i.value < 0 ? 0.0 : (model.marker(i).p_BM - model.bodies[b].p_PJ).norm();
  };
  std::vector<JointCentreTarget> out;
  const auto rasi = Seen(model, y, "RASI"), lasi = Seen(model, y, "LASI");
  const auto rpsi = Seen(model, y, "RPSI"), lpsi = Seen(model, y, "LPSI"), sacr = Seen(model, y, "SACR");
  if (!rasi || !lasi || !((rpsi && lpsi) || sacr)) return out;
  // The pelvis frame of the markers.
  const Eigen::Vector3d origin = (*rasi + *lasi) / 2;
  Eigen::Vector3d ey = (*lasi - *rasi).normalized();
  Eigen::Vector3d ex = origin - (rpsi && lpsi ? (*rpsi + *lpsi) / 2 : *sacr);
  ex = (ex - ex.dot(ey) * ey).normalized();
  Eigen::Matrix3d R;
  R << ex, ey, ex.cross(ey);
  const double D = m.inter_asis > 0 ? m.inter_asis : (*lasi - *rasi).norm();
  const char* side[2] = {"R", "L"};
  const char* suffix[2] = {"_r", "_l"};
  for (int s = 0; s < 2; ++s) {
    const int thigh = model.FindBody(std::string("thigh") + suffix[s]).value;
    const int shank = model.FindBody(std::string("shank") + suffix[s]).value;
    const int foot = model.FindBody(std::string("foot") + suffix[s]).value;
    if (thigh < 0 || shank < 0 || foot < 0) continue;
    const std::string S = side[s];
    const auto kne = Seen(model, y, S + "KNE"), thi = Seen(model, y, S + "THI");
    const auto ank = Seen(model, y, S + "ANK"), tib = Seen(model, y, S + "TIB");
    // The leg length as it is measured (ASIS to the medial malleolus, through the knee): the
    // first fit's ASIS → knee centre → ankle centre where it was not measured.
    const double L = m.leg_length[s] > 0 ? m.leg_length[s]
                     : stand_in ? ((s == 0 ? *rasi : *lasi) - fit->p_WB[shank]).norm() +
                                      (fit->p_WB[shank] - fit->p_WB[foot]).norm()
                                : 0;
    if (!(L > 0)) continue;
    const Eigen::Vector3d hjc = origin + R * DavisHipCentre(L, D, m.asis_trochanter[s], m.marker_radius, s == 0);
    out.push_back({BodyIndex(thigh), hjc});
    const double knee_d = m.knee_width[s] > 0 ? m.knee_width[s] / 2 + m.marker_radius
                          : stand_in          ? model_half_width(S + "KNE", shank)
                                              : 0;
    if (!kne || !thi || !(knee_d > 0)) continue;
    const auto kjc = ChordJointCentre(hjc, *kne, *thi, knee_d);
    if (!kjc) continue;
    out.push_back({BodyIndex(shank), *kjc});
    const double ankle_d = m.ankle_width[s] > 0 ? m.ankle_width[s] / 2 + m.marker_radius
                           : stand_in           ? model_half_width(S + "ANK", foot)
                                                : 0;
    if (!ank || !tib || !(ankle_d > 0)) continue;
    if (const auto ajc = ChordJointCentre(*kjc, *ank, *tib, ankle_d)) out.push_back({BodyIndex(foot), *ajc});
  }
  return out;
}

}  // namespace myolive::biomech
