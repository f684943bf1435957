#include "drivers/replay/c3d_trial.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

namespace myolive::replay {
namespace {

double LengthToMetres(const std::string& units) {
  std::string u;
  for (char c : units) u.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  if (u == "m") return 1;
  if (u == "cm") return 1e-2;
  return 1e-3;  // "mm", and files that leave the unit empty
}

struct PlateAxes {
  Eigen::Matrix3d R_WP;      // file lab axes
  Eigen::Vector3d center_W;  // file lab axes, point units
};

PlateAxes AxesOf(const files::C3dForcePlate& p) {
  biomech::ForcePlate g;
  g.corners = p.corners;
  const biomech::PlateFrame f = biomech::CalcPlateFrame(g);
  return {f.R_WP, f.center_W};
}

Eigen::Vector3d OriginVector(const files::C3dForcePlate& p) {
  if (p.type == 3) return Eigen::Vector3d::Zero();  // moments already about the surface centre
  Eigen::Vector3d o = p.origin;
  if (o.z() > 0) o.z() = -o.z();
  return o;
}

std::string Upper(const std::string& s) {
  std::string u;
  for (char c : s) u.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  return u;
}

}  // namespace

biomech::SubjectMeasurements PlugInGaitMeasurements(const C3dTrial& trial) {
  biomech::SubjectMeasurements m;
  auto mm = [&](const std::string& name) {
    for (const auto& [k, v] : trial.processing)
      if (Upper(k) == name && v > 0 && v < 3000) return v * 1e-3;
    return 0.0;
  };
  const char* side[2] = {"R", "L"};
  for (int s = 0; s < 2; ++s) {
    const std::string S = side[s];
    m.leg_length[s] = mm(S + "LEGLENGTH");
    m.knee_width[s] = mm(S + "KNEEWIDTH");
    m.ankle_width[s] = mm(S + "ANKLEWIDTH");
    m.asis_trochanter[s] = mm(S + "ASISTROCANTERDISTANCE");
  }
  m.inter_asis = mm("INTERASISDISTANCE");
  if (const double d = mm("MARKERDIAMETER"); d > 0) m.marker_radius = d / 2;
  return m;
}

files::UpAxis C3dUpAxis(const files::C3dFile& f) {
  const files::C3dParameter* y = f.Find("POINT", "Y_SCREEN");
  if (y && !y->strings.empty() && (y->strings[0] == "+Y" || y->strings[0] == "-Y"))
    return files::UpAxis::kY;
  return files::UpAxis::kZ;
}

std::vector<std::string> C3dModelOutputs(const files::C3dFile& f) {
  std::vector<std::string> out;
  for (const char* name : {"ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS"})
    if (const files::C3dParameter* p = f.Find("POINT", name))
      out.insert(out.end(), p->strings.begin(), p->strings.end());
  return out;
}

biomech::ForcePlate PlateGeometry(const files::C3dFile& f, int plate) {
  const files::C3dForcePlate& p = f.plates.at(plate);
  const double s = LengthToMetres(f.point_units);
  const files::UpAxis up = C3dUpAxis(f);
  const PlateAxes axes = AxesOf(p);
  biomech::ForcePlate g;
  g.name = "plate" + std::to_string(plate + 1);
  for (int k = 0; k < 4; ++k) g.corners[k] = files::FromFileAxes(p.corners[k] * s, up);
  g.origin = files::FromFileAxes((axes.center_W - axes.R_WP * OriginVector(p)) * s, up);
  return biomech::FacingUp(g);
}

biomech::PlateSample PlateSampleAt(const files::C3dFile& f, int plate, int row) {
  const files::C3dForcePlate& p = f.plates.at(plate);
  const files::C3dWrench w = files::PlateWrench(f, plate, row);
  const Eigen::Matrix3d R = AxesOf(p).R_WP;
  const files::UpAxis up = C3dUpAxis(f);
  biomech::PlateSample s;
  s.f_W = files::FromFileAxes(R * w.force, up);
  s.n_WO = files::FromFileAxes(R * w.moment, up);
  if (!s.f_W.allFinite() || !s.n_WO.allFinite()) s = biomech::PlateSample();
  return s;
}

C3dTrial ToTrial(const files::C3dFile& f) {
  C3dTrial t;
  t.file_up = C3dUpAxis(f);
  t.analog_rate = f.analog_rate();
  const std::vector<std::string> outputs = C3dModelOutputs(f);
  std::vector<int> keep;
  for (int i = 0; i < f.num_points(); ++i)
    if (std::find(outputs.begin(), outputs.end(), f.point_labels[i]) == outputs.end()) keep.push_back(i);
  const double s = LengthToMetres(f.point_units);
  t.markers.rate = f.point_rate;
  for (int i : keep) t.markers.names.emplace_back(files::WithoutSubject(f.point_labels[i]));
  const int n = f.num_frames();
  t.markers.xyz.resize(n, 3 * static_cast<long>(keep.size()));
  t.markers.time.resize(n);
  for (int fr = 0; fr < n; ++fr) {
    t.markers.time[fr] = (f.first_frame - 1 + fr) / f.point_rate;
    for (size_t k = 0; k < keep.size(); ++k) {
      const Eigen::Vector3d v = f.points.block<1, 3>(fr, 3 * keep[k]).transpose();
      t.markers.xyz.block<1, 3>(fr, 3 * k) = files::FromFileAxes(v * s, t.file_up).transpose();
    }
  }
  for (const files::C3dParameter& p : f.parameters)
    if (p.group == "PROCESSING" && p.numbers.size() == 1 && std::isfinite(p.numbers[0]))
      t.processing[p.name] = p.numbers[0];
  for (const auto& [name, v] : t.processing)
    if (Upper(name) == "BODYMASS" && v > 10 && v < 400) t.body_mass = v;
  for (int p = 0; p < static_cast<int>(f.plates.size()); ++p) t.plates.push_back(PlateGeometry(f, p));
  t.samples.assign(n, std::vector<biomech::PlateSample>(f.plates.size()));
  if (f.analog_per_frame > 0)
    for (int fr = 0; fr < n; ++fr)
      for (int p = 0; p < static_cast<int>(f.plates.size()); ++p)
        t.samples[fr][p] = PlateSampleAt(f, p, fr * f.analog_per_frame);
  return t;
}

files::MarkerTable CameraPoints(const files::MarkerTable& all, const biomech::Model& model) {
  files::MarkerTable t;
  t.rate = all.rate;
  t.time = all.time;
  std::vector<int> keep;
  for (int c = 0; c < all.num_markers(); ++c)
    if (all.names[c].starts_with('*') || model.FindMarker(all.names[c]).value >= 0) keep.push_back(c);
  t.xyz.resize(all.num_frames(), 3 * static_cast<long>(keep.size()));
  for (size_t k = 0; k < keep.size(); ++k) {
    t.names.push_back(all.names[keep[k]]);
    t.xyz.middleCols<3>(3 * k) = all.xyz.middleCols<3>(3 * keep[k]);
  }
  return t;
}

}  // namespace myolive::replay
