#include "drivers/replay/forces_file.h"

#include <algorithm>
#include <cctype>
#include <pugixml.hpp>

namespace myolive::replay {

using Eigen::Vector3d;

namespace {
const char* kSuffix[9] = {"_ground_force_vx", "_ground_force_vy", "_ground_force_vz",
                          "_ground_force_px", "_ground_force_py", "_ground_force_pz",
                          "_ground_torque_x", "_ground_torque_y", "_ground_torque_z"};
}

files::TimeSeries PlateForcesToStorage(const biomech::Model& model, const std::vector<double>& time,
                                       const std::vector<std::vector<biomech::PlateSample>>& samples,
                                       files::UpAxis up, double threshold) {
  const int np = static_cast<int>(model.force_plates.size());
  files::TimeSeries t;
  t.name = "ground_reactions";
  t.time = time;
  for (const auto& p : model.force_plates)
    for (const char* s : kSuffix) t.labels.push_back(p.name + s);
  t.data.resize(time.size(), 9 * np);
  for (size_t r = 0; r < time.size(); ++r) {
    for (int j = 0; j < np; ++j) {
      const biomech::PlateSample& s = samples[r][j];
      const biomech::PlateReading rd = biomech::CalcPlateReading(model.force_plates[j], s, threshold);
      const Vector3d torque = s.n_WO - (rd.cop_W - model.force_plates[j].origin).cross(s.f_W);
      t.data.row(r).segment<3>(9 * j) = files::ToFileAxes(s.f_W, up).transpose();
      t.data.row(r).segment<3>(9 * j + 3) = files::ToFileAxes(rd.cop_W, up).transpose();
      t.data.row(r).segment<3>(9 * j + 6) = files::ToFileAxes(torque, up).transpose();
    }
  }
  t.metadata = {{"units", "N, m, N*m"}};
  return t;
}

files::TimeSeries FootLoadsToStorage(const std::vector<double>& time,
                                     const std::vector<std::array<biomech::PlateSample, 2>>& feet,
                                     files::UpAxis up, double threshold) {
  files::TimeSeries t;
  t.name = "ground_reactions_per_foot";
  t.time = time;
  for (const char* side : {"r", "l"}) {
    for (const char* c : {"vx", "vy", "vz", "px", "py", "pz"}) t.labels.push_back(std::string("ground_force_") + side + "_" + c);
    for (const char* c : {"x", "y", "z"}) t.labels.push_back(std::string("ground_torque_") + side + "_" + c);
  }
  t.data.setZero(time.size(), 18);
  for (size_t r = 0; r < time.size(); ++r)
    for (int s = 0; s < 2; ++s) {
      const biomech::PlateSample& w = feet[r][s];
      Vector3d cop = Vector3d::Zero(), torque = w.n_WO;
      if (w.f_W.z() > threshold) {
        const biomech::CenterOfPressure c =
            biomech::CalcCenterOfPressure(w.f_W, w.n_WO, Vector3d::Zero(), Eigen::Matrix3d::Identity(), 0);
        cop = c.point, torque = Vector3d(0, 0, c.free_moment);
      }
      t.data.row(r).segment<3>(9 * s) = files::ToFileAxes(w.f_W, up).transpose();
      t.data.row(r).segment<3>(9 * s + 3) = files::ToFileAxes(cop, up).transpose();
      t.data.row(r).segment<3>(9 * s + 6) = files::ToFileAxes(torque, up).transpose();
    }
  t.metadata = {{"units", "N, m, N*m"}};
  return t;
}

PlateForces PlateForcesFromStorage(const biomech::Model& model, const files::TimeSeries& mot,
                                   files::UpAxis up) {
  const int np = static_cast<int>(model.force_plates.size());
  std::vector<int> col(9 * np);
  for (int j = 0; j < np; ++j)
    for (int c = 0; c < 9; ++c) {
      const std::string label = model.force_plates[j].name + kSuffix[c];
      col[9 * j + c] = mot.Column(label);
      if (col[9 * j + c] < 0)
        throw files::FormatError("forces file: no column '" + label + "' for plate " +
                                 model.force_plates[j].name);
    }
  PlateForces out;
  out.time = mot.time;
  out.samples.resize(mot.num_rows(), std::vector<biomech::PlateSample>(np));
  for (int r = 0; r < mot.num_rows(); ++r)
    for (int j = 0; j < np; ++j) {
      auto v = [&](int c) {
        return files::FromFileAxes(Vector3d(mot.data(r, col[9 * j + c]), mot.data(r, col[9 * j + c + 1]),
                                            mot.data(r, col[9 * j + c + 2])),
                                   up);
      };
      biomech::PlateSample& s = out.samples[r][j];
      s.f_W = v(0);
      s.n_WO = (v(3) - model.force_plates[j].origin).cross(s.f_W) + v(6);
    }
  return out;
}

bool HasPlateColumns(const biomech::Model& model, const files::TimeSeries& mot) {
  if (model.force_plates.empty()) return false;
  for (const auto& p : model.force_plates)
    for (const char* c : kSuffix)
      if (mot.Column(p.name + c) < 0) return false;
  return true;
}

namespace {

struct LoadColumns {
  std::string name;
  int foot = -1;  // index into model.feet
  int force = -1, point = -1, torque = -1;  // first of three columns each (torque −1: none)
};

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Index into model.feet of the foot on `side` (0 right, 1 left): the foot whose name ends
// in _r / _l, else the side's position.
int FootOfSide(const biomech::Model& model, int side) {
  for (size_t f = 0; f < model.feet.size(); ++f)
    if (Lower(model.bodies[model.feet[f]].name).ends_with(side == 0 ? "_r" : "_l")) return static_cast<int>(f);
  return side < static_cast<int>(model.feet.size()) ? side : -1;
}

// 0 right, 1 left, −1 unknown, from a body name or an identifier.
int SideOf(const std::string& name, bool identifier) {
  const std::string n = Lower(name);
  if (n.find("right") != std::string::npos) return 0;
  if (n.find("left") != std::string::npos) return 1;
  if (n.ends_with("_r") || n.find("_r_") != std::string::npos || (identifier && n.starts_with("r_"))) return 0;
  if (n.ends_with("_l") || n.find("_l_") != std::string::npos || (identifier && n.starts_with("l_"))) return 1;
  return -1;
}

// The first of three columns <id>x, <id>y, <id>z; −1 if absent; throws if only some are there.
int Triple(const files::TimeSeries& mot, const std::string& id, const std::string& what) {
  const int x = mot.Column(id + "x"), y = mot.Column(id + "y"), z = mot.Column(id + "z");
  if (x < 0 && y < 0 && z < 0) return -1;
  if (x < 0 || y != x + 1 || z != x + 2)
    throw files::FormatError("forces file: " + what + " columns " + id + "x, " + id + "y, " + id +
                             "z must be present and adjacent");
  return x;
}

LoadColumns ColumnsOf(const files::TimeSeries& mot, const std::string& force_id,
                      const std::string& point_id, const std::string& torque_id) {
  LoadColumns l;
  l.name = force_id;
  l.force = Triple(mot, force_id, "force");
  if (l.force < 0) throw files::FormatError("forces file: no columns " + force_id + "x/y/z");
  l.point = Triple(mot, point_id, "point");
  if (l.point < 0) throw files::FormatError("forces file: no point columns " + point_id + "x/y/z for " + force_id);
  l.torque = torque_id.empty() ? -1 : Triple(mot, torque_id, "torque");
  return l;
}

std::vector<LoadColumns> LoadsFromXml(const biomech::Model& model, const files::TimeSeries& mot,
                                      const pugi::xml_document& doc, const std::string& path) {
  std::vector<LoadColumns> loads;
  for (const pugi::xpath_node& n : doc.select_nodes("//ExternalLoads/objects/ExternalForce")) {
    const pugi::xml_node f = n.node();
    const std::string name = f.attribute("name").as_string();
    auto text = [&](const char* tag) { return std::string(f.child(tag).text().as_string()); };
    for (const char* tag : {"force_expressed_in_body", "point_expressed_in_body"})
      if (!text(tag).empty() && text(tag) != "ground")
        throw files::FormatError(path + ": ExternalForce " + name + ": " + tag + " '" + text(tag) +
                                 "' is not supported (only ground)");
    const std::string body = text("applied_to_body");
    const int side = SideOf(body, false);
    if (side < 0)
      throw files::FormatError(path + ": ExternalForce " + name + ": cannot tell which foot '" + body +
                               "' is (its name should end in _r or _l)");
    LoadColumns l = ColumnsOf(mot, text("force_identifier"), text("point_identifier"), text("torque_identifier"));
    l.name = name;
    l.foot = FootOfSide(model, side);
    loads.push_back(l);
  }
  if (loads.empty()) throw files::FormatError(path + ": no ExternalLoads/objects/ExternalForce");
  return loads;
}

std::vector<LoadColumns> LoadsFromNames(const biomech::Model& model, const files::TimeSeries& mot) {
  std::vector<LoadColumns> loads;
  for (const std::string& label : mot.labels) {
    const size_t at = label.find("ground_force");
    if (at == std::string::npos || !label.ends_with("vx")) continue;
    const std::string id = label.substr(0, label.size() - 1);  // …ground_force…v
    std::string point = id, torque = id.substr(0, id.size() - 1);
    point.back() = 'p';
    torque.replace(at, std::string("ground_force").size(), "ground_torque");
    LoadColumns l = ColumnsOf(mot, id, point, torque);
    const int side = SideOf(id, true);
    if (side >= 0) l.foot = FootOfSide(model, side);
    loads.push_back(l);
  }
  if (loads.empty())
    throw files::FormatError("forces file: neither the model's plate columns (" +
                             (model.force_plates.empty() ? std::string("no plates") : model.force_plates[0].name + "_ground_force_vx …") +
                             ") nor OpenSim's per-foot columns (ground_force_vx …, ground_force_r_vx …)");
  return loads;
}

GroundLoads Loads(const files::TimeSeries& mot, files::UpAxis up,
                  const std::vector<LoadColumns>& loads);

}  // namespace

GroundLoads GroundLoadsFromStorage(const biomech::Model& model, const files::TimeSeries& mot,
                                   files::UpAxis up, const std::string& external_loads) {
  if (external_loads.empty()) return Loads(mot, up, LoadsFromNames(model, mot));
  pugi::xml_document doc;
  const pugi::xml_parse_result ok = doc.load_file(external_loads.c_str());
  if (!ok) throw files::FormatError(external_loads + ": not an XML file (" + ok.description() + ")");
  return Loads(mot, up, LoadsFromXml(model, mot, doc, external_loads));
}

GroundLoads GroundLoadsFromXmlText(const biomech::Model& model, const files::TimeSeries& mot, files::UpAxis up,
                                   const std::string& xml, const std::string& source) {
  pugi::xml_document doc;
  const pugi::xml_parse_result ok = doc.load_buffer(xml.data(), xml.size());
  if (!ok) throw files::FormatError(source + ": not XML (" + ok.description() + ")");
  return Loads(mot, up, LoadsFromXml(model, mot, doc, source));
}

namespace {

GroundLoads Loads(const files::TimeSeries& mot, files::UpAxis up,
                  const std::vector<LoadColumns>& loads) {
  if (loads.size() > static_cast<size_t>(biomech::kMaxPlates))
    throw files::FormatError("forces file: " + std::to_string(loads.size()) + " loads, at most " +
                             std::to_string(biomech::kMaxPlates));
  GroundLoads g;
  for (const LoadColumns& l : loads) {
    biomech::ForcePlate p;
    p.name = l.name;
    p.corners = {Vector3d(1, 1, 0), Vector3d(-1, 1, 0), Vector3d(-1, -1, 0), Vector3d(1, -1, 0)};
    p.foot = l.foot;
    g.plates.push_back(p);
  }
  g.forces.time = mot.time;
  g.forces.samples.resize(mot.num_rows(), std::vector<biomech::PlateSample>(loads.size()));
  for (int r = 0; r < mot.num_rows(); ++r)
    for (size_t j = 0; j < loads.size(); ++j) {
      auto v = [&](int c) {
        return files::FromFileAxes(Vector3d(mot.data(r, c), mot.data(r, c + 1), mot.data(r, c + 2)), up);
      };
      biomech::PlateSample& s = g.forces.samples[r][j];
      s.f_W = v(loads[j].force);
      // The point is meaningless (often left at its last value) where there is no force.
      s.n_WO = s.f_W.squaredNorm() > 0 ? v(loads[j].point).cross(s.f_W) : Vector3d::Zero();
      if (loads[j].torque >= 0) s.n_WO += v(loads[j].torque);
      if (!s.f_W.allFinite() || !s.n_WO.allFinite())
        throw files::FormatError("forces file: row " + std::to_string(r + 1) + ": load " + loads[j].name +
                                 " is not finite");
    }
  return g;
}

}  // namespace

void PlateForces::At(double t, std::vector<biomech::PlateSample>* out) const {
  if (time.empty()) return;
  const auto it = std::lower_bound(time.begin(), time.end(), t);
  if (it == time.begin() || it == time.end()) {
    *out = samples[it == time.begin() ? 0 : time.size() - 1];
    return;
  }
  const size_t i = it - time.begin();
  const double u = (t - time[i - 1]) / (time[i] - time[i - 1]);
  out->resize(samples[i].size());
  for (size_t j = 0; j < samples[i].size(); ++j) {
    (*out)[j].f_W = (1 - u) * samples[i - 1][j].f_W + u * samples[i][j].f_W;
    (*out)[j].n_WO = (1 - u) * samples[i - 1][j].n_WO + u * samples[i][j].n_WO;
  }
}

}  // namespace myolive::replay
