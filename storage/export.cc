#include "storage/export.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "formats/c3d.h"
#include "formats/opensim_files.h"
#include "server/biomech/gait_cycles.h"
#include "storage/gait_tables.h"
#include "storage/trials.h"

namespace myolive::storage {

ExportWhat ParseExportWhat(const std::string& s) {
  if (s == "markers") return ExportWhat::kMarkers;
  if (s == "kinematics") return ExportWhat::kKinematics;
  if (s == "torques") return ExportWhat::kTorques;
  if (s == "grf") return ExportWhat::kGrf;
  if (s == "muscles") return ExportWhat::kMuscles;
  if (s == "clinical") return ExportWhat::kClinical;
  if (s == "steps") return ExportWhat::kSteps;
  if (s == "cycles") return ExportWhat::kCycles;
  throw std::invalid_argument("what= takes markers, kinematics, torques, grf, muscles, clinical, steps or cycles, not '" +
                              s + "'");
}

ExportFormat ParseExportFormat(const std::string& s) {
  if (s == "csv") return ExportFormat::kCsv;
  if (s == "trc") return ExportFormat::kTrc;
  if (s == "mot") return ExportFormat::kMot;
  if (s == "sto") return ExportFormat::kSto;
  if (s == "c3d") return ExportFormat::kC3d;
  throw std::invalid_argument("format= takes csv, trc, mot, sto or c3d, not '" + s + "'");
}

namespace {

const char* WhatName(ExportWhat w) {
  switch (w) {
    case ExportWhat::kMarkers: return "markers";
    case ExportWhat::kKinematics: return "kinematics";
    case ExportWhat::kTorques: return "torques";
    case ExportWhat::kGrf: return "grf";
    case ExportWhat::kMuscles: return "muscles";
    case ExportWhat::kClinical: return "clinical";
    case ExportWhat::kSteps: return "steps";
    case ExportWhat::kCycles: return "cycles";
  }
  return "?";
}

std::string Conventions(ExportWhat w, bool per_kg) {
  switch (w) {
    case ExportWhat::kMarkers:
      return "labeled measured markers; lab axes of the file (TRC: OpenSim y-up, x forward, z right); "
             "missing markers empty";
    case ExportWhat::kKinematics:
      return "generalized coordinates z in rad and m: pelvis position (lab axes x forward, y left, z "
             "up) and absolute angles A = Rz(gamma) Ry(beta) Rx(alpha) of each body with a spherical "
             "joint (not relative joint angles); revolute and universal joints relative, about their axes";
    case ExportWhat::kTorques:
      return std::string("joint moments on the child body in the parent body's axes (x forward, y left, z up "
                         "in the reference pose): _y positive = rotation of the child about +y (hip "
                         "extension, knee flexion, ankle plantarflexion); pelvis_residual_* = residual "
                         "force (N) and moment (N*m, about the pelvis origin) in lab axes") +
             (per_kg ? "; moments per kg of body mass (N*m/kg), forces per kg (N/kg)" : "; N*m and N");
    case ExportWhat::kGrf:
      return "ground reaction force on each foot (N, lab axes x forward, y left, z up) and its centre of "
             "pressure (m); zero when the foot is off the plates";
    case ExportWhat::kMuscles:
      return "muscle activations F/F0 (static optimization, 2023 paper Eq. 22), 0..1";
    case ExportWhat::kClinical:
      return "Plug-in Gait: angles of the distal segment to the proximal (YXZ Cardan; ankle YZX), pelvis "
             "and foot progression to the progression frame, deg; flexion, adduction, internal rotation, "
             "dorsiflexion, anterior tilt, obliquity up +. Internal moments on the distal segment in its "
             "anatomical axes, N*m/kg (X extensor / plantarflexor +, Y abductor + = external adduction, Z "
             "external rotator +); powers W/kg, generation +; empty where the frame was not tracked";
    case ExportWhat::kSteps:
      return "one row per stride (foot strike to the next of the same side), times in s; step and stride "
             "length, width in m along and across the direction of travel; stance peaks in the clinical "
             "variables' units (N*m/kg, W/kg, deg), NaN unless the whole stance was on plates; "
             "implausible: why the stride is no walking stride (empty: plausible); not_attributable: 1 where a "
             "plate under the foot carried the other foot too during the stance (a treadmill's cross-step: "
             "no kinetics)";
    case ExportWhat::kCycles:
      return "each plausible stride's clinical variables of its side (Plug-in Gait conventions, as the "
             "clinical export) at 0..100 % of its cycle (foot strike to the next), linear interpolation; "
             "stride: its row in the steps export";
  }
  return "";
}

// The labeled measured markers of the result frames (m, lab axes; NaN where not seen).
files::MarkerTable LabeledMarkers(const v1::TrialRecord& t, const std::vector<v1::Frame>& frames,
                                  const std::vector<v1::RawFrame>& raw, const ExportNames& names) {
  files::MarkerTable m;
  m.rate = t.camera_rate() > 0 ? t.camera_rate() : 100;
  m.names = names.markers;
  for (const auto& f : frames) m.time.push_back(f.time());
  m.xyz = Eigen::MatrixXd::Constant(frames.size(), 3 * m.names.size(), NAN);
  size_t r = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    while (r < raw.size() && raw[r].number() < frames[i].number()) ++r;
    if (r == raw.size() || raw[r].number() != frames[i].number()) continue;
    int finite = 0;  // the frame's labels index its finite points
    for (int c = 0; c + 2 < raw[r].points_size(); c += 3) {
      if (!std::isfinite(raw[r].points(c)) || !std::isfinite(raw[r].points(c + 1)) || !std::isfinite(raw[r].points(c + 2))) continue;
      const int label = finite < frames[i].point_labels_size() ? frames[i].point_labels(finite) : -1;
      ++finite;
      if (label < 0 || label >= static_cast<int>(m.names.size())) continue;
      for (int a = 0; a < 3; ++a) m.xyz(i, 3 * label + a) = raw[r].points(c + a);
    }
  }
  return m;
}

// The result frames' clinical variables (frames × n; NaN where a frame has none).
Eigen::MatrixXd ClinicalValues(const std::vector<v1::Frame>& frames, size_t n) {
  Eigen::MatrixXd v = Eigen::MatrixXd::Constant(frames.size(), n, NAN);
  for (size_t i = 0; i < frames.size(); ++i)
    for (int c = 0; c < frames[i].clinical_size() && c < static_cast<int>(n); ++c) v(i, c) = frames[i].clinical(c);
  return v;
}

// The raw frames' plate samples at the result frames (frames × 6 per plate; zero when absent).
Eigen::MatrixXd PlateSamples(const std::vector<v1::Frame>& frames, const std::vector<v1::RawFrame>& raw,
                             int plates) {
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(frames.size(), 6 * plates);
  size_t r = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    while (r < raw.size() && raw[r].number() < frames[i].number()) ++r;
    if (r == raw.size() || raw[r].number() != frames[i].number()) continue;
    for (int c = 0; c < 6 * plates && c < raw[r].plates_size(); ++c) s(i, c) = raw[r].plates(c);
  }
  return s;
}

}  // namespace

namespace {

// Plug-in Gait's outputs as points after the markers: "RKneeAngles" from RKneeAngles_X/_Y/_Z,
// powers ("RKneePower_Z") in Z; moments N·m/kg → N·mm/kg as Vicon writes them.
void AddClinicalPoints(const ClinicalPoints& cp, files::C3dFile* c) {
  if (cp.values.rows() != c->num_frames() || cp.values.cols() != static_cast<long>(cp.ids.size()) ||
      cp.units.size() != cp.ids.size())
    throw std::invalid_argument("C3D: clinical values must be frames × variables, with a unit each");
  std::vector<std::string> angles, moments, powers;
  std::vector<std::string> names;  // outputs in order of first appearance
  std::vector<std::array<int, 3>> columns;
  std::vector<double> scale;
  for (size_t k = 0; k < cp.ids.size(); ++k) {
    const std::string& id = cp.ids[k];
    const size_t us = id.rfind('_');
    const std::string name = id.substr(0, us);
    const int axis = us == std::string::npos || id.size() != us + 2 ? -1 : id[us + 1] - 'X';
    if (axis < 0 || axis > 2) throw std::invalid_argument("C3D: clinical id " + id + " is not NAME_X, _Y or _Z");
    auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      names.push_back(name);
      columns.push_back({-1, -1, -1});
      const std::string& unit = cp.units[k];
      scale.push_back(unit == "N*m/kg" ? 1e3 : 1.0);
      (unit == "deg" ? angles : unit == "W/kg" ? powers : moments).push_back(name);
      it = names.end() - 1;
    }
    columns[it - names.begin()][axis] = static_cast<int>(k);
  }
  const int nf = c->num_frames(), np = c->num_points();
  c->points.conservativeResize(nf, 3 * (np + static_cast<int>(names.size())));
  c->residuals.conservativeResize(nf, np + static_cast<int>(names.size()));
  for (size_t n = 0; n < names.size(); ++n) {
    c->point_labels.push_back(names[n]);
    for (int i = 0; i < nf; ++i) {
      bool valid = true;
      for (int a = 0; a < 3; ++a) {
        const int col = columns[n][a];
        const double v = col < 0 ? 0.0 : cp.values(i, col) * scale[n];
        valid = valid && std::isfinite(v);
        c->points(i, 3 * (np + n) + a) = v;
      }
      c->residuals(i, np + n) = valid ? 0.0 : -1.0;
      if (!valid) c->points.block<1, 3>(i, 3 * (np + n)).setConstant(NAN);
    }
  }
  c->point_descriptions.resize(np);
  c->point_descriptions.insert(c->point_descriptions.end(), names.size(), "myolive clinical (Plug-in Gait conventions)");
  c->point_strings = {{"ANGLES", angles}, {"ANGLE_UNITS", {"deg"}}, {"MOMENTS", moments},
                      {"MOMENT_UNITS", {"Nmm/kg"}}, {"POWERS", powers}, {"POWER_UNITS", {"W/kg"}}};
}

}  // namespace

std::string TakeToC3d(const files::MarkerTable& m, const std::vector<ExportNames::Plate>& plates,
                      const Eigen::MatrixXd& samples, const std::vector<files::C3dEvent>& events,
                      const ClinicalPoints* clinical) {
  files::C3dFile c;
  c.point_rate = m.rate;
  c.point_units = "mm";
  c.point_labels = m.names;
  c.points = m.xyz * 1e3;
  c.residuals = Eigen::MatrixXd::Zero(m.num_frames(), m.num_markers());
  for (int i = 0; i < m.num_frames(); ++i)
    for (int k = 0; k < m.num_markers(); ++k)
      if (!m.xyz.block<1, 3>(i, 3 * k).allFinite()) c.residuals(i, k) = -1;
  const int np = static_cast<int>(plates.size());
  if (np > 0 && (samples.rows() != m.num_frames() || samples.cols() != 6 * np))
    throw std::invalid_argument("C3D: plate samples must be frames × 6 per plate");
  c.analog_per_frame = np > 0 ? 1 : 0;
  c.analog = Eigen::MatrixXd::Zero(np > 0 ? m.num_frames() : 0, 6 * np);
  for (int p = 0; p < np; ++p) {
    const ExportNames::Plate& g = plates[p];
    files::C3dForcePlate plate;
    plate.type = 2;
    // C3D plates are described in their own z-down axes: the corners in reverse order, which
    // keeps x̂ and turns ŷ and ẑ over.
    for (int k = 0; k < 4; ++k) plate.corners[k] = g.corners[3 - k] * 1e3;
    const Eigen::Matrix3d R = g.R_WP * Eigen::Vector3d(1, -1, -1).asDiagonal();
    plate.origin = R.transpose() * (g.center - g.origin) * 1e3;
    for (int k = 0; k < 6; ++k) plate.channels.push_back(6 * p + k);
    c.plates.push_back(plate);
    for (const char* a : {"Fx", "Fy", "Fz"}) c.analog_labels.push_back(a + std::to_string(p + 1)), c.analog_units.push_back("N");
    for (const char* a : {"Mx", "My", "Mz"}) c.analog_labels.push_back(a + std::to_string(p + 1)), c.analog_units.push_back("Nmm");
    for (int i = 0; i < m.num_frames(); ++i) {
      c.analog.block<1, 3>(i, 6 * p) = (R.transpose() * samples.block<1, 3>(i, 6 * p).transpose()).transpose();
      c.analog.block<1, 3>(i, 6 * p + 3) = (R.transpose() * samples.block<1, 3>(i, 6 * p + 3).transpose() * 1e3).transpose();
    }
  }
  c.events = events;
  if (clinical) AddClinicalPoints(*clinical, &c);
  return files::WriteC3d(c);
}

std::string ExportFileName(int64_t trial, const ExportOptions& o) {
  static const char* ext[] = {"csv", "trc", "mot", "sto", "c3d"};
  return "trial-" + std::to_string(trial) + "-" + (o.format == ExportFormat::kC3d ? "take" : WhatName(o.what)) +
         "." + ext[static_cast<int>(o.format)];
}

namespace {

// The frames' complete strides (steps) or the normalised cycles of the clinical variables of
// their side, from the frames' own values, of the plausible ones the frames cover (cycles).
void GaitTables(const std::vector<v1::Frame>& frames, const ExportNames& names, ExportWhat what, std::ostream& out) {
  std::vector<v1::GaitStride> strides;
  for (const v1::Frame& f : frames)
    for (const v1::GaitStride& g : f.gait_strides())
      if (g.complete()) strides.push_back(g);
  if (what == ExportWhat::kSteps) return WriteStepsCsv(out, strides);
  // Each side's variables: the ids with its letter ("RKneeAngles_X"), in Frame.clinical's order.
  std::array<std::vector<int>, 2> columns;
  std::vector<std::string> variables;
  for (size_t c = 0; c < names.clinical.size(); ++c) {
    const std::string& id = names.clinical[c];
    if (id.empty() || (id[0] != 'R' && id[0] != 'L')) continue;
    columns[id[0] == 'R' ? 0 : 1].push_back(static_cast<int>(c));
    if (id[0] == 'R') variables.push_back(id.substr(1));
  }
  const Eigen::MatrixXd values = ClinicalValues(frames, names.clinical.size());
  std::vector<double> t(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) t[i] = frames[i].time();
  std::vector<CycleCurves> cycles;
  std::vector<double> y;
  for (size_t k = 0; k < strides.size(); ++k) {
    const v1::GaitStride& g = strides[k];
    if (!g.implausible().empty() || g.side() > 1 || columns[g.side()].size() != variables.size()) continue;
    if (t.empty() || g.strike() < t.front() || g.next_strike() > t.back()) continue;  // not all in the frames
    // The stride's frames, with one on either side to interpolate to its ends.
    const size_t from = std::max<size_t>(std::lower_bound(t.begin(), t.end(), g.strike()) - t.begin(), 1) - 1;
    const size_t to = std::min<size_t>(std::upper_bound(t.begin(), t.end(), g.next_strike()) - t.begin() + 1, t.size());
    if (to <= from) continue;
    CycleCurves c{static_cast<int>(g.side()), static_cast<int>(k + 1),
                  Eigen::MatrixXd(variables.size(), biomech::kCyclePoints)};
    for (size_t v = 0; v < variables.size(); ++v) {
      y.clear();
      for (size_t i = from; i < to; ++i) y.push_back(values(i, columns[g.side()][v]));
      double row[biomech::kCyclePoints];
      biomech::NormalizeCycle(t.data() + from, y.data(), static_cast<int>(to - from), g.strike(), g.next_strike(), row);
      for (int p = 0; p < biomech::kCyclePoints; ++p) c.curves(v, p) = row[p];
    }
    cycles.push_back(std::move(c));
  }
  WriteCyclesCsv(out, variables, cycles);
}

}  // namespace

std::string ExportTrial(Database& db, int64_t trial, const ExportNames& names, const ExportOptions& o) {
  const auto t = GetTrial(db, trial);
  if (!t) throw std::invalid_argument("no trial " + std::to_string(trial));
  if ((o.what == ExportWhat::kSteps || o.what == ExportWhat::kCycles) && o.format != ExportFormat::kCsv)
    throw std::invalid_argument(std::string(WhatName(o.what)) + " export as csv");
  if ((o.format == ExportFormat::kTrc) != (o.what == ExportWhat::kMarkers) && o.format != ExportFormat::kCsv &&
      o.format != ExportFormat::kC3d)
    throw std::invalid_argument(o.what == ExportWhat::kMarkers ? "markers export as trc or csv"
                                                                : "time series export as mot, sto or csv");
  v1::TrialSettings settings;
  (void)google::protobuf::util::JsonStringToMessage(t->settings(), &settings);
  std::ostringstream k;
  for (int i = 0; i < settings.scale_factors_size(); ++i) k << (i ? " " : "") << settings.scale_factors(i);
  const double mass = settings.subject_mass();
  if (o.per_kg && !(mass > 0)) throw std::invalid_argument("per_kg needs the trial's subject mass, which is unknown");
  const std::vector<std::pair<std::string, std::string>> provenance = {
      {"conventions", Conventions(o.what, o.per_kg)},
      {"trial", std::to_string(trial) + " " + t->name()},
      {"subject", t->subject_code().empty() ? "(none)" : t->subject_code()},
      {"subject_mass_kg", std::to_string(mass)},
      {"scale_factors", k.str()},
      {"model", settings.model() + " protocol " + settings.protocol()},
      {"filter", t->filter()},
      {"range_s", o.from > -1e300 || o.to < 1e300 ? std::to_string(o.from) + " to " + std::to_string(o.to) : "whole trial"},
      {"software", names.software}};

  if (o.max_frames > 0) {
    Statement n = db.Prepare("SELECT count(*) FROM result_frames WHERE trial_id = ? AND time >= ? AND time <= ?");
    n.Bind(1, trial).Bind(2, o.from).Bind(3, o.to);
    n.Step();
    if (n.Int(0) > o.max_frames)
      throw std::length_error("trial " + std::to_string(trial) + " has " + std::to_string(n.Int(0)) +
                              " frames in that range; an export takes at most " + std::to_string(o.max_frames) +
                              ": export a time range (from, to in s)");
  }
  const std::vector<v1::Frame> frames = ReadResultFrames(db, trial, o.from, o.to, 100000000);
  std::vector<double> time;
  for (const auto& f : frames) time.push_back(f.time());
  std::ostringstream out;
  if (o.what == ExportWhat::kSteps || o.what == ExportWhat::kCycles) {
    for (const auto& [key, v] : provenance) out << "# " << key << ": " << v << "\n";
    GaitTables(frames, names, o.what, out);
    return out.str();
  }
  if (o.what == ExportWhat::kMarkers || o.format == ExportFormat::kC3d) {
    const std::vector<v1::RawFrame> raw =
        ReadRawFrames(db, t->source_trial() ? t->source_trial() : trial, o.from, o.to, 100000000);
    const files::MarkerTable m = LabeledMarkers(*t, frames, raw, names);
    if (o.format == ExportFormat::kC3d) {
      std::vector<files::C3dEvent> events;
      for (const v1::Event& e : t->events()) events.push_back({"", e.kind(), e.time()});
      for (const v1::Frame& f : frames)
        for (const v1::GaitEvent& g : f.gait_events())
          events.push_back({g.side() == 0 ? "Right" : "Left",
                            g.kind() == v1::GaitEvent::FOOT_STRIKE ? "Foot Strike" : "Foot Off", g.time()});
      ClinicalPoints cp{names.clinical, names.clinical_units, ClinicalValues(frames, names.clinical.size())};
      const bool has_clinical = std::any_of(frames.begin(), frames.end(), [](const v1::Frame& f) { return f.clinical_size() > 0; });
      return TakeToC3d(m, names.plates, PlateSamples(frames, raw, static_cast<int>(names.plates.size())), events,
                       has_clinical ? &cp : nullptr);
    }
    if (o.format == ExportFormat::kTrc) {
      files::WriteTrc(out, m, ExportFileName(trial, o));
      return out.str();
    }
    out << std::setprecision(9);
    for (const auto& [key, v] : provenance) out << "# " << key << ": " << v << "\n";
    out << "time_s";
    for (const auto& n : m.names) out << "," << n << "_x_m," << n << "_y_m," << n << "_z_m";
    out << "\n";
    for (int i = 0; i < m.num_frames(); ++i) {
      out << m.time[i];
      for (int c = 0; c < m.xyz.cols(); ++c) {
        out << ",";
        if (std::isfinite(m.xyz(i, c))) out << m.xyz(i, c);
      }
      out << "\n";
    }
    return out.str();
  }
  files::TimeSeries ts;
  ts.name = WhatName(o.what);
  ts.time = time;
  std::string unit;
  auto column = [&](auto&& get, int n) {
    ts.data.resize(frames.size(), n);
    for (size_t i = 0; i < frames.size(); ++i)
      for (int c = 0; c < n; ++c) ts.data(i, c) = get(frames[i], c);
  };
  switch (o.what) {
    case ExportWhat::kKinematics:
      ts.labels = names.coordinates;
      column([](const v1::Frame& f, int c) { return c < f.coordinates_size() ? f.coordinates(c) : NAN; }, ts.labels.size());
      unit = "rad|m";
      break;
    case ExportWhat::kTorques:
      ts.labels = names.efforts;
      column([&](const v1::Frame& f, int c) {
        return (c < f.efforts_size() ? f.efforts(c) : NAN) / (o.per_kg ? mass : 1.0);
      }, ts.labels.size());
      unit = o.per_kg ? "N*m/kg" : "N*m";
      break;
    case ExportWhat::kGrf:
      for (const auto& foot : names.feet)
        for (const char* c : {"_force_x", "_force_y", "_force_z", "_cop_x", "_cop_y", "_cop_z"}) ts.labels.push_back(foot + c);
      column([](const v1::Frame& f, int c) -> double {
        const int foot = c / 6, comp = c % 6;
        if (foot >= f.feet_size()) return NAN;
        const auto& r = f.feet(foot);
        if (comp < 3) return comp < r.force_size() ? r.force(comp) : 0.0;
        return comp - 3 < r.cop_size() ? r.cop(comp - 3) : 0.0;
      }, ts.labels.size());
      unit = "N|m";
      break;
    case ExportWhat::kClinical:
      ts.labels = names.clinical;
      ts.data = ClinicalValues(frames, names.clinical.size());
      unit = "deg|N*m/kg|W/kg";
      break;
    case ExportWhat::kMuscles:
      ts.labels = names.muscles;
      column([](const v1::Frame& f, int c) { return c < f.muscle_activations_size() ? f.muscle_activations(c) : NAN; }, ts.labels.size());
      unit = "1";
      break;
    default:
      break;
  }
  if (o.format == ExportFormat::kCsv) {
    out << std::setprecision(9);
    for (const auto& [key, v] : provenance) out << "# " << key << ": " << v << "\n";
    out << "# units: " << unit << "\ntime_s";
    for (const auto& l : ts.labels) out << "," << l;
    out << "\n";
    for (int i = 0; i < ts.num_rows(); ++i) {
      out << ts.time[i];
      for (int c = 0; c < ts.data.cols(); ++c) out << "," << ts.data(i, c);
      out << "\n";
    }
    return out.str();
  }
  ts.metadata = provenance;
  ts.metadata.insert(ts.metadata.begin(), {"units", unit});
  files::WriteStorage(out, ts);
  return out.str();
}

}  // namespace myolive::storage
