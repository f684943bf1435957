#include "formats/opensim_files.h"

#include <filesystem>

#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

namespace myolive::files {

namespace {

constexpr double kMaxMagnitude = 1e9;  // beyond any coordinate (mm) or force (N) in a lab
constexpr size_t kMaxLine = 1 << 24;

[[noreturn]] void Fail(const std::string& source, int line, const std::string& what) {
  throw FormatError(source + ":" + std::to_string(line) + ": " + what);
}

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

// Splits on tabs, keeping empty fields; strips '\r' and surrounding spaces of each field.
std::vector<std::string> SplitTabs(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t tab = line.find('\t', start);
    out.push_back(Trim(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start)));
    if (tab == std::string::npos) break;
    start = tab + 1;
  }
  while (!out.empty() && out.back().empty()) out.pop_back();  // trailing tabs are fine
  return out;
}

// Splits on any whitespace (MOT/STO rows and labels).
std::vector<std::string> SplitSpace(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream s(line);
  std::string w;
  while (s >> w) out.push_back(w);
  return out;
}

bool ParseNumber(const std::string& s, double* v) {
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  const auto r = std::from_chars(b, e, *v);
  return r.ec == std::errc() && r.ptr == e;
}

double Number(const std::string& s, const std::string& source, int line, const std::string& what) {
  double v;
  if (!ParseNumber(s, &v)) Fail(source, line, what + ": '" + s + "' is not a number");
  if (!std::isfinite(v)) Fail(source, line, what + ": " + s + " is not a finite number");
  if (std::abs(v) > kMaxMagnitude) Fail(source, line, what + ": " + s + " is implausibly large");
  return v;
}

class LineReader {
 public:
  LineReader(std::istream& in, const std::string& source) : in_(in), source_(source) {}
  bool Next(std::string* line) {
    if (!std::getline(in_, *line)) return false;
    ++number_;
    if (line->size() > kMaxLine) Fail(source_, number_, "line too long");
    if (!line->empty() && line->back() == '\r') line->pop_back();
    return true;
  }
  std::string Require(const std::string& what) {
    std::string line;
    if (!Next(&line)) Fail(source_, number_ + 1, "file ends early: expected " + what);
    return line;
  }
  int number() const { return number_; }

 private:
  std::istream& in_;
  const std::string& source_;
  int number_ = 0;
};

std::ifstream OpenIn(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw FormatError(path + ": cannot open file");
  return f;
}

std::string Format(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

}  // namespace

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::string ReadBinaryFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Eigen::Vector3d FromFileAxes(const Eigen::Vector3d& v, UpAxis up) {
  return up == UpAxis::kZ ? v : Eigen::Vector3d(v.x(), -v.z(), v.y());
}

Eigen::Vector3d ToFileAxes(const Eigen::Vector3d& v, UpAxis up) {
  return up == UpAxis::kZ ? v : Eigen::Vector3d(v.x(), v.z(), -v.y());
}

MarkerTable ReadTrc(std::istream& in, const std::string& source, UpAxis up) {
  LineReader r(in, source);
  std::string line = r.Require("the PathFileType line");
  if (line.rfind("PathFileType", 0) != 0)
    Fail(source, r.number(), "not a TRC file: line 1 must start with PathFileType");
  static const char* kKeys[] = {"DataRate", "CameraRate",   "NumFrames",          "NumMarkers",
                                "Units",    "OrigDataRate", "OrigDataStartFrame", "OrigNumFrames"};
  std::vector<std::string> keys, values;
  for (const auto& k : SplitTabs(r.Require("the header keys"))) if (!k.empty()) keys.push_back(k);
  for (int i = 0; i < 8; ++i)
    if (static_cast<int>(keys.size()) <= i || keys[i] != kKeys[i])
      Fail(source, r.number(), std::string("expected header key ") + kKeys[i] + " at position " +
                                   std::to_string(i + 1));
  for (const auto& v : SplitTabs(r.Require("the header values"))) if (!v.empty()) values.push_back(v);
  if (values.size() < 8)
    Fail(source, r.number(), "expected 8 header values, got " + std::to_string(values.size()));
  const int vline = r.number();
  MarkerTable t;
  t.rate = Number(values[0], source, vline, "DataRate");
  if (t.rate <= 0) Fail(source, vline, "DataRate must be positive");
  const double nframes = Number(values[2], source, vline, "NumFrames");
  const double nmarkers = Number(values[3], source, vline, "NumMarkers");
  if (nframes < 0 || nframes != std::floor(nframes) || nframes > 1e8)
    Fail(source, vline, "NumFrames must be a whole number, got " + values[2]);
  if (nmarkers < 0 || nmarkers != std::floor(nmarkers) || nmarkers > 1e5)
    Fail(source, vline, "NumMarkers must be a whole number, got " + values[3]);
  double scale;
  if (values[4] == "mm") scale = 1e-3;
  else if (values[4] == "m") scale = 1.0;
  else if (values[4] == "cm") scale = 1e-2;
  else Fail(source, vline, "Units must be mm, cm or m, got '" + values[4] + "'");
  const int nm = static_cast<int>(nmarkers);
  // Labels: Frame#, Time, then one name per marker (followed by two empty fields).
  const std::vector<std::string> labels = SplitTabs(r.Require("the marker names"));
  if (labels.size() < 2 || labels[0] != "Frame#" || labels[1] != "Time")
    Fail(source, r.number(), "expected 'Frame#<tab>Time<tab><marker names>'");
  for (size_t i = 2; i < labels.size(); ++i)
    if (!labels[i].empty()) t.names.push_back(labels[i]);
  if (t.num_markers() != nm)
    Fail(source, r.number(), "expected " + std::to_string(nm) + " marker names (NumMarkers), got " +
                                 std::to_string(t.names.size()));
  std::vector<std::string> sub;
  for (const auto& s : SplitTabs(r.Require("the X1 Y1 Z1 sub-labels"))) if (!s.empty()) sub.push_back(s);
  if (static_cast<int>(sub.size()) != 3 * nm)
    Fail(source, r.number(), "expected " + std::to_string(3 * nm) + " sub-labels, got " +
                                 std::to_string(sub.size()));
  for (int i = 0; i < nm; ++i)
    for (int c = 0; c < 3; ++c)
      if (sub[3 * i + c] != std::string(1, "XYZ"[c]) + std::to_string(i + 1))
        Fail(source, r.number(), "sub-label " + std::to_string(3 * i + c + 1) + " must be " +
                                     std::string(1, "XYZ"[c]) + std::to_string(i + 1) + ", got '" +
                                     sub[3 * i + c] + "'");
  std::vector<double> rows;
  while (r.Next(&line)) {
    if (Trim(line).empty()) continue;
    std::vector<std::string> f = SplitTabs(line);
    if (static_cast<int>(f.size()) > 3 * nm + 2)
      Fail(source, r.number(), "expected " + std::to_string(3 * nm + 2) + " fields, got " +
                                   std::to_string(f.size()));
    if (f.size() < 2) Fail(source, r.number(), "expected frame number and time");
    f.resize(3 * nm + 2);  // trailing missing markers may be cut off entirely
    Number(f[0], source, r.number(), "Frame#");
    t.time.push_back(Number(f[1], source, r.number(), "Time"));
    if (t.time.size() > 1 && !(t.time.back() > t.time[t.time.size() - 2]))
      Fail(source, r.number(), "time must increase");
    for (int i = 0; i < nm; ++i) {
      int empty = 0;
      for (int c = 0; c < 3; ++c) empty += f[2 + 3 * i + c].empty();
      if (empty == 3) {
        for (int c = 0; c < 3; ++c) rows.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      if (empty != 0)
        Fail(source, r.number(), "marker " + t.names[i] + " has " + std::to_string(3 - empty) +
                                     " of 3 coordinates (a missing marker has all 3 empty)");
      Eigen::Vector3d v;
      for (int c = 0; c < 3; ++c)
        v[c] = scale * Number(f[2 + 3 * i + c], source, r.number(),
                              t.names[i] + " " + std::string(1, "XYZ"[c]));
      v = FromFileAxes(v, up);
      rows.insert(rows.end(), v.data(), v.data() + 3);
    }
  }
  if (t.num_frames() != static_cast<int>(nframes))
    Fail(source, r.number(), "expected " + std::to_string(static_cast<long>(nframes)) +
                                 " frames (NumFrames), got " + std::to_string(t.num_frames()) +
                                 (t.num_frames() < nframes ? " (truncated?)" : ""));
  t.xyz = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      rows.data(), t.num_frames(), 3 * nm);
  return t;
}

MarkerTable ReadTrcFile(const std::string& path, UpAxis up) {
  std::ifstream f = OpenIn(path);
  return ReadTrc(f, path, up);
}

void WriteTrc(std::ostream& out, const MarkerTable& t, const std::string& filename, UpAxis up,
              const std::string& units) {
  const double scale = units == "mm" ? 1e3 : units == "m" ? 1.0 : 0.0;
  if (scale == 0) throw FormatError("TRC units must be mm or m, got '" + units + "'");
  const int nf = t.num_frames(), nm = t.num_markers();
  out << "PathFileType\t4\t(X/Y/Z)\t" << filename << "\n"
      << "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame"
         "\tOrigNumFrames\n"
      << Format(t.rate) << "\t" << Format(t.rate) << "\t" << nf << "\t" << nm << "\t" << units
      << "\t" << Format(t.rate) << "\t1\t" << nf << "\n";
  out << "Frame#\tTime";
  for (const auto& n : t.names) out << "\t" << n << "\t\t";
  out << "\n\t";
  for (int i = 1; i <= nm; ++i) out << "\tX" << i << "\tY" << i << "\tZ" << i;
  out << "\n\n";
  for (int f = 0; f < nf; ++f) {
    out << f + 1 << "\t" << Format(t.time[f]);
    for (int i = 0; i < nm; ++i) {
      const Eigen::Vector3d v = t.xyz.row(f).segment<3>(3 * i).transpose();
      if (!v.allFinite()) {
        out << "\t\t\t";
        continue;
      }
      const Eigen::Vector3d w = scale * ToFileAxes(v, up);
      out << "\t" << Format(w.x()) << "\t" << Format(w.y()) << "\t" << Format(w.z());
    }
    out << "\n";
  }
}

void WriteTrcFile(const std::string& path, const MarkerTable& t, UpAxis up,
                  const std::string& units) {
  std::ofstream f(path);
  if (!f) throw FormatError(path + ": cannot write file");
  const size_t slash = path.find_last_of('/');
  WriteTrc(f, t, slash == std::string::npos ? path : path.substr(slash + 1), up, units);
  if (!f) throw FormatError(path + ": write failed");
}

int TimeSeries::Column(const std::string& label) const {
  for (int i = 0; i < static_cast<int>(labels.size()); ++i)
    if (labels[i] == label) return i;
  return -1;
}

TimeSeries ReadStorage(std::istream& in, const std::string& source) {
  LineReader r(in, source);
  TimeSeries t;
  std::string line;
  long n_rows = -1, n_cols = -1;
  bool first = true, ended = false;
  while (r.Next(&line)) {
    const std::string s = Trim(line);
    if (s == "endheader") {
      ended = true;
      break;
    }
    const size_t eq = s.find('=');
    if (eq == std::string::npos) {
      if (first) t.name = s;
      first = false;
      continue;
    }
    first = false;
    const std::string key = Trim(s.substr(0, eq)), value = Trim(s.substr(eq + 1));
    if (key == "nRows" || key == "nColumns") {
      const double v = Number(value, source, r.number(), key);
      if (v < 0 || v != std::floor(v)) Fail(source, r.number(), key + " must be a whole number");
      (key == "nRows" ? n_rows : n_cols) = static_cast<long>(v);
    } else if (key == "inDegrees") {
      if (value != "yes" && value != "no")
        Fail(source, r.number(), "inDegrees must be yes or no, got '" + value + "'");
      t.in_degrees = value == "yes";
    } else if (key != "version") {
      t.metadata.emplace_back(key, value);
    }
    if (r.number() > 1000) Fail(source, r.number(), "no endheader line in the first 1000 lines");
  }
  if (!ended) Fail(source, r.number(), "file ends before the endheader line");
  std::vector<std::string> labels = SplitSpace(r.Require("the column labels"));
  if (labels.empty() || labels[0] != "time")
    Fail(source, r.number(), "the first column label must be 'time'");
  labels.erase(labels.begin());
  t.labels = labels;
  const int nc = static_cast<int>(labels.size());
  if (n_cols >= 0 && n_cols != nc + 1)
    Fail(source, r.number(), "nColumns says " + std::to_string(n_cols) + " but there are " +
                                 std::to_string(nc + 1) + " labels");
  std::vector<double> rows;
  while (r.Next(&line)) {
    const std::vector<std::string> f = SplitSpace(line);
    if (f.empty()) continue;
    if (static_cast<int>(f.size()) != nc + 1)
      Fail(source, r.number(), "expected " + std::to_string(nc + 1) + " values, got " +
                                   std::to_string(f.size()));
    t.time.push_back(Number(f[0], source, r.number(), "time"));
    if (t.time.size() > 1 && t.time.back() < t.time[t.time.size() - 2])
      Fail(source, r.number(), "time must not decrease");
    for (int c = 0; c < nc; ++c) rows.push_back(Number(f[c + 1], source, r.number(), labels[c]));
  }
  if (n_rows >= 0 && n_rows != t.num_rows())
    Fail(source, r.number(), "nRows says " + std::to_string(n_rows) + " but there are " +
                                 std::to_string(t.num_rows()) + " rows" +
                                 (t.num_rows() < n_rows ? " (truncated?)" : ""));
  t.data = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      rows.data(), t.num_rows(), nc);
  return t;
}

TimeSeries ReadStorageFile(const std::string& path) {
  std::ifstream f = OpenIn(path);
  return ReadStorage(f, path);
}

void WriteStorage(std::ostream& out, const TimeSeries& t) {
  if (t.data.rows() != t.num_rows() || t.data.cols() != static_cast<long>(t.labels.size()))
    throw FormatError("time series '" + t.name + "': data is " + std::to_string(t.data.rows()) +
                      "×" + std::to_string(t.data.cols()) + ", expected " +
                      std::to_string(t.num_rows()) + "×" + std::to_string(t.labels.size()));
  out << (t.name.empty() ? "myolive" : t.name) << "\nversion=1\nnRows=" << t.num_rows()
      << "\nnColumns=" << t.labels.size() + 1 << "\ninDegrees=" << (t.in_degrees ? "yes" : "no")
      << "\n";
  for (const auto& [k, v] : t.metadata) out << k << "=" << v << "\n";
  out << "endheader\ntime";
  for (const auto& l : t.labels) out << "\t" << l;
  out << "\n";
  for (int i = 0; i < t.num_rows(); ++i) {
    out << Format(t.time[i]);
    for (long c = 0; c < t.data.cols(); ++c) out << "\t" << Format(t.data(i, c));
    out << "\n";
  }
}

void WriteStorageFile(const std::string& path, const TimeSeries& t) {
  std::ofstream f(path);
  if (!f) throw FormatError(path + ": cannot write file");
  WriteStorage(f, t);
  if (!f) throw FormatError(path + ": write failed");
}

}  // namespace myolive::files
