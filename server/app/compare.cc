// `myolive compare --ours DIR|clinical.sto --reference FILE.c3d|FILE.sto [--json] [--stance]
//   [--mass KG] [--variables A,B,…] [--csv FILE]`: agreement of our clinical variables with another tool's —
// a Plug-in Gait C3D's model outputs (angles, moments, powers) or an OpenSim result (IK angles,
// inverse-dynamics moments) — per variable over the frames both have: r, RMS, offset.
#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "myolive/v1/summary.pb.h"
#include "server/app/cli.h"
#include "server/app/offline.h"
#include "server/biomech/clinical.h"
#include "formats/c3d.h"
#include "formats/opensim_files.h"

namespace myolive::app {

namespace {

// A reference variable: values at times, NaN where the tool has none.
struct Series {
  std::vector<double> time, value;
};

struct Agreement {
  std::string name, unit;
  int n = 0;
  double r = NAN, rms = NAN, offset = NAN, rms_centered = NAN, peak_ours = NAN, peak_reference = NAN;
  double lag = NAN, r_at_lag = NAN;  // s: the delay of ours that maximises r (±0.1 s), and that r
};

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// Plug-in Gait outputs of a C3D for our names: "RKneeAngles_X" is component X of point
// RKneeAngles (or RKneeAnglesV, as Nexus names angles). Moments are converted to N·m/kg from POINT:MOMENT_UNITS (Plug-in Gait: N·mm/kg).
std::map<std::string, Series> FromC3d(const std::string& path) {
  const files::C3dFile f = files::ReadC3dFile(path);
  double moment_scale = 1e-3;
  if (const files::C3dParameter* u = f.Find("POINT", "MOMENT_UNITS"); u && !u->strings.empty()) {
    const std::string s = Upper(u->strings[0]);
    moment_scale = s.find("NMM") != std::string::npos || s.find("N.MM") != std::string::npos ? 1e-3 : 1.0;
  }
  std::map<std::string, Series> out;
  const std::vector<std::string> names = biomech::ClinicalNames();
  const std::vector<std::string> units = biomech::ClinicalUnits();
  for (size_t v = 0; v < names.size(); ++v) {
    const std::string group = names[v].substr(0, names[v].size() - 2);
    const int axis = names[v].back() - 'X';
    int p = f.Point(group);
    if (p < 0) p = f.Point(group + "V");  // Nexus's angles: RKneeAnglesV
    if (p < 0) continue;
    const double scale = units[v] == "N*m/kg" ? moment_scale : 1.0;
    Series s;
    for (int fr = 0; fr < f.num_frames(); ++fr) {
      s.time.push_back((f.first_frame - 1 + fr) / f.point_rate);
      s.value.push_back(f.points(fr, 3 * p + axis) * scale);
    }
    out[names[v]] = std::move(s);
  }
  if (out.empty())
    throw std::runtime_error(path + ": no Plug-in Gait outputs (points named RHipAngles, RKneeMoment, …)");
  return out;
}

// OpenSim's coordinates and inverse-dynamics moments (Rajagopal's conventions: knee flexion +)
// for our names, with the sign that turns theirs into ours.
struct OpenSimName {
  const char* opensim;
  const char* ours;
  double sign;
  bool moment;
};
constexpr OpenSimName kOpenSim[] = {
    {"hip_flexion_r", "RHipAngles_X", 1, false},      {"hip_adduction_r", "RHipAngles_Y", 1, false},
    {"hip_rotation_r", "RHipAngles_Z", 1, false},     {"knee_angle_r", "RKneeAngles_X", 1, false},
    {"ankle_angle_r", "RAnkleAngles_X", 1, false},    {"hip_flexion_l", "LHipAngles_X", 1, false},
    {"hip_adduction_l", "LHipAngles_Y", 1, false},    {"hip_rotation_l", "LHipAngles_Z", 1, false},
    {"knee_angle_l", "LKneeAngles_X", 1, false},      {"ankle_angle_l", "LAnkleAngles_X", 1, false},
    {"hip_flexion_r_moment", "RHipMoment_X", -1, true}, {"hip_adduction_r_moment", "RHipMoment_Y", -1, true},
    {"knee_angle_r_moment", "RKneeMoment_X", -1, true}, {"ankle_angle_r_moment", "RAnkleMoment_X", -1, true},
    {"hip_flexion_l_moment", "LHipMoment_X", -1, true}, {"hip_adduction_l_moment", "LHipMoment_Y", -1, true},
    {"knee_angle_l_moment", "LKneeMoment_X", -1, true}, {"ankle_angle_l_moment", "LAnkleMoment_X", -1, true}};

std::map<std::string, Series> FromOpenSim(const std::string& path, double mass) {
  const files::TimeSeries t = files::ReadStorageFile(path);
  bool degrees = true;
  for (const auto& [k, v] : t.metadata)
    if (k == "inDegrees") degrees = v != "no";
  std::map<std::string, Series> out;
  for (const OpenSimName& n : kOpenSim) {
    const int c = t.Column(n.opensim);
    if (c < 0) continue;
    if (n.moment && !(mass > 0))
      throw UsageError(path + ": moments need the body mass (--mass, or summary.json beside our results)");
    const double scale = n.sign * (n.moment ? 1 / mass : degrees ? 1.0 : 180 / M_PI);
    Series s;
    s.time = t.time;
    for (int r = 0; r < t.num_rows(); ++r) s.value.push_back(t.data(r, c) * scale);
    out[n.ours] = std::move(s);
  }
  if (out.empty())
    throw std::runtime_error(path + ": no OpenSim coordinate or moment columns we know (hip_flexion_r, "
                             "knee_angle_r_moment, …)");
  return out;
}

// The reference's value nearest t (within half its sample interval), NaN if none.
double At(const Series& s, double t) {
  if (s.time.size() < 2) return NAN;
  const double dt = (s.time.back() - s.time.front()) / (s.time.size() - 1);
  const auto it = std::lower_bound(s.time.begin(), s.time.end(), t - dt / 2);
  if (it == s.time.end() || std::abs(*it - t) > dt / 2 + 1e-9) return NAN;
  return s.value[it - s.time.begin()];
}

Agreement Compare(const std::string& name, const std::string& unit, const std::vector<double>& ours,
                  const std::vector<double>& ref) {
  Agreement a;
  a.name = name, a.unit = unit;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, sd2 = 0;
  a.peak_ours = a.peak_reference = -INFINITY;
  for (size_t i = 0; i < ours.size(); ++i) {
    const double x = ours[i], y = ref[i];
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    ++a.n;
    sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y, sd2 += (x - y) * (x - y);
    a.peak_ours = std::max(a.peak_ours, x), a.peak_reference = std::max(a.peak_reference, y);
  }
  if (a.n < 2) {
    a.peak_ours = a.peak_reference = NAN;
    return a;
  }
  const double n = a.n, cx = sxx - sx * sx / n, cy = syy - sy * sy / n, cxy = sxy - sx * sy / n;
  a.r = cx > 0 && cy > 0 ? cxy / std::sqrt(cx * cy) : NAN;
  a.rms = std::sqrt(sd2 / n);
  a.offset = (sx - sy) / n;
  a.rms_centered = std::sqrt(std::max(0.0, sd2 / n - a.offset * a.offset));
  return a;
}

}  // namespace

int RunCompare(const std::vector<std::string>& argv) {
  const Args a(argv, {"--ours", "--reference", "--mass", "--variables", "--csv"}, {"--json", "--stance"});
  if (!a.positional.empty()) throw UsageError("unexpected argument '" + a.positional[0] + "'");
  if (!a.has("--ours") || !a.has("--reference")) throw UsageError("compare needs --ours and --reference");
  namespace fs = std::filesystem;
  const fs::path ours_path = a.get("--ours");
  const fs::path dir = fs::is_directory(ours_path) ? ours_path : ours_path.parent_path();
  const std::string clinical_path = fs::is_directory(ours_path) ? (ours_path / "clinical.sto").string() : ours_path.string();
  if (!fs::exists(clinical_path))
    throw std::runtime_error(clinical_path + ": no such file (run `myolive process` first: it writes clinical.sto)");
  const files::TimeSeries ours = files::ReadStorageFile(clinical_path);
  double mass = 0;
  if (a.has("--mass")) {
    mass = a.number("--mass", 0, 0, 500);
  } else if (fs::exists(dir / "summary.json")) {
    std::ifstream in(dir / "summary.json");
    std::stringstream ss;
    ss << in.rdbuf();
    v1::ProcessSummary s;
    google::protobuf::util::JsonParseOptions o;
    o.ignore_unknown_fields = true;
    if (google::protobuf::util::JsonStringToMessage(ss.str(), &s, o).ok()) mass = s.body_mass();
  }
  const std::string ref_path = a.get("--reference");
  const std::map<std::string, Series> ref =
      files::LowerExtension(ref_path) == ".c3d" ? FromC3d(ref_path) : FromOpenSim(ref_path, mass);
  // Stance: the frames where our grf.sto has the side's foot loaded (> 20 N) by a measured
  // reaction (not the EKF-D's estimate beside the plates: the reference has no plate there), for
  // moments.
  std::vector<std::vector<bool>> stance;
  const bool use_stance = a.has("--stance");
  if (use_stance) {
    if (!fs::exists(dir / "grf.sto")) throw std::runtime_error((dir / "grf.sto").string() + ": needed by --stance");
    const files::TimeSeries g = files::ReadStorageFile((dir / "grf.sto").string());
    for (const std::string foot : {"foot_r", "foot_l"}) {
      const int c = g.Column(foot + "_force_z"), e = g.Column(foot + "_estimated");
      if (c < 0) throw std::runtime_error((dir / "grf.sto").string() + ": no column " + foot + "_force_z");
      std::vector<bool> on(ours.num_rows(), false);
      for (int r = 0; r < ours.num_rows() && r < g.num_rows(); ++r) on[r] = g.data(r, c) > 20 && !(e >= 0 && g.data(r, e) > 0);
      stance.push_back(on);
    }
  }
  std::vector<std::string> wanted;
  if (a.has("--variables")) {
    std::stringstream ss(a.get("--variables"));
    for (std::string v; std::getline(ss, v, ',');) wanted.push_back(v);
  }
  const std::vector<std::string> names = biomech::ClinicalNames(), units = biomech::ClinicalUnits();
  std::vector<Agreement> rows;
  // --csv: the frames side by side (time, then ours and the reference's per variable compared).
  std::vector<std::string> csv_names;
  std::vector<std::vector<double>> csv_columns;
  for (size_t v = 0; v < names.size(); ++v) {
    const auto it = ref.find(names[v]);
    const int c = ours.Column(names[v]);
    if (it == ref.end() || c < 0) continue;
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), names[v]) == wanted.end()) continue;
    if (units[v] == "W/kg" && names[v].back() != 'Z') continue;
    const bool kinetic = units[v] != "deg";
    // Ours against the reference delayed by `lag` (ours lagging: the reference at t − lag).
    auto pairs = [&](double lag, std::vector<double>* x, std::vector<double>* y) {
      x->clear(), y->clear();
      for (int r = 0; r < ours.num_rows(); ++r) {
        if (use_stance && kinetic && !stance[names[v][0] == 'R' ? 0 : 1][r]) continue;
        x->push_back(ours.data(r, c));
        y->push_back(At(it->second, ours.time[r] - lag));
      }
    };
    std::vector<double> x, y;
    pairs(0, &x, &y);
    Agreement row = Compare(names[v], units[v], x, y);
    if (a.has("--csv")) {
      csv_names.push_back(names[v]), csv_names.push_back(names[v] + "_reference");
      std::vector<double> xo, yo;
      for (int r = 0; r < ours.num_rows(); ++r) {
        const bool in = !(use_stance && kinetic && !stance[names[v][0] == 'R' ? 0 : 1][r]);
        xo.push_back(in ? ours.data(r, c) : NAN), yo.push_back(in ? At(it->second, ours.time[r]) : NAN);
      }
      csv_columns.push_back(xo), csv_columns.push_back(yo);
    }
    const double dt = ours.num_rows() > 1 ? (ours.time.back() - ours.time.front()) / (ours.num_rows() - 1) : 0;
    for (int k = -10; dt > 0 && k <= 10; ++k) {
      pairs(k * dt, &x, &y);
      const Agreement shifted = Compare(names[v], units[v], x, y);
      if (std::isfinite(shifted.r) && !(shifted.r <= row.r_at_lag)) row.r_at_lag = shifted.r, row.lag = k * dt;
    }
    rows.push_back(row);
  }
  if (rows.empty()) throw std::runtime_error("compare: no variable in common between " + clinical_path + " and " + ref_path);
  if (a.has("--csv")) {
    std::ofstream csv(a.get("--csv"));
    if (!csv) throw std::runtime_error(a.get("--csv") + ": cannot write");
    csv << "time";
    for (const auto& n : csv_names) csv << "," << n;
    csv << "\n" << std::setprecision(9);
    for (int r = 0; r < ours.num_rows(); ++r) {
      csv << ours.time[r];
      for (const auto& col : csv_columns) {
        csv << ",";
        if (std::isfinite(col[r])) csv << col[r];
      }
      csv << "\n";
    }
  }
  if (a.has("--json")) {
    std::cout << "[";
    for (size_t i = 0; i < rows.size(); ++i) {
      const Agreement& r = rows[i];
      auto num = [](double v) { return std::isfinite(v) ? std::to_string(v) : std::string("null"); };
      std::cout << (i ? ",\n " : "\n ") << "{\"variable\":\"" << r.name << "\",\"unit\":\"" << r.unit
                << "\",\"frames\":" << r.n << ",\"r\":" << num(r.r) << ",\"rms\":" << num(r.rms)
                << ",\"offset\":" << num(r.offset) << ",\"rms_centered\":" << num(r.rms_centered)
                << ",\"peak_ours\":" << num(r.peak_ours) << ",\"peak_reference\":" << num(r.peak_reference)
                << ",\"lag_s\":" << num(r.lag) << ",\"r_at_lag\":" << num(r.r_at_lag) << "}";
    }
    std::cout << "\n]\n";
    return 0;
  }
  std::cout << "ours: " << clinical_path << "\nreference: " << ref_path
            << (use_stance ? "\nmoments and powers over our stance frames (foot loaded > 20 N)" : "") << "\n"
            << "offset = mean(ours - reference); rms_c: RMS with the offset removed; peaks: maxima;\n"
            << "lag: the delay of ours (within 0.1 s) that maximises r, and r there\n";
  std::cout << std::left << std::setw(22) << "variable" << std::setw(8) << "unit" << std::right
            << std::setw(7) << "frames" << std::setw(8) << "r" << std::setw(9) << "rms" << std::setw(9)
            << "offset" << std::setw(9) << "rms_c" << std::setw(10) << "peak" << std::setw(10) << "peak_ref"
            << std::setw(8) << "lag_ms" << std::setw(8) << "r_lag" << "\n";
  std::cout << std::fixed;
  for (const Agreement& r : rows) {
    const int digits = r.unit == "deg" ? 1 : 3;
    std::cout << std::left << std::setw(22) << r.name << std::setw(8) << r.unit << std::right << std::setw(7)
              << r.n << std::setprecision(3) << std::setw(8) << r.r << std::setprecision(digits) << std::setw(9)
              << r.rms << std::setw(9) << r.offset << std::setw(9) << r.rms_centered << std::setw(10)
              << r.peak_ours << std::setw(10) << r.peak_reference << std::setprecision(0) << std::setw(8)
              << r.lag * 1e3 << std::setprecision(3) << std::setw(8) << r.r_at_lag << "\n";
  }
  return 0;
}

}  // namespace myolive::app
