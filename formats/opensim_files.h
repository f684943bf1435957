// OpenSim's text formats: TRC (marker trajectories) and MOT/STO (time series), read and written
// by OpenSim's own header rules (opensim-core TRCFileAdapter, Storage). Readers are strict and
// every error names the file, the line and what was expected.
//
// Axes: inside myolive x forward, y left, z up. OpenSim files are y-up (x forward, z right); a
// lab file may be z-up. The caller says which (UpAxis) and the conversion is done here:
//   y-up file (x, y, z)  ->  myolive (x, −z, y).
#pragma once

#include <Eigen/Core>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace myolive::files {

struct FormatError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class UpAxis { kY, kZ };

// A path's extension in lower case, with its dot (".c3d"); empty when it has none.
std::string LowerExtension(const std::string& path);
// A whole file's bytes; FormatError "<path>: cannot open" when it cannot be read.
std::string ReadBinaryFile(const std::string& path);

Eigen::Vector3d FromFileAxes(const Eigen::Vector3d& v, UpAxis up);
Eigen::Vector3d ToFileAxes(const Eigen::Vector3d& v, UpAxis up);

struct MarkerTable {
  double rate = 100;  // Hz
  std::vector<std::string> names;
  std::vector<double> time;  // s
  Eigen::MatrixXd xyz;       // frames × 3·markers, metres, myolive axes; NaN = missing
  int num_frames() const { return static_cast<int>(time.size()); }
  int num_markers() const { return static_cast<int>(names.size()); }
};

// TRC: line 1 "PathFileType", then the 8 keys DataRate … OrigNumFrames in this order and their
// values, then "Frame# Time <names>", then "X1 Y1 Z1 …", then rows; empty fields are missing
// markers. Units mm or m (converted to m).
MarkerTable ReadTrc(std::istream& in, const std::string& source, UpAxis up = UpAxis::kY);
MarkerTable ReadTrcFile(const std::string& path, UpAxis up = UpAxis::kY);
// Writes in `units` ("mm" or "m"), tab-separated, missing markers as empty fields.
void WriteTrc(std::ostream& out, const MarkerTable& t, const std::string& filename,
              UpAxis up = UpAxis::kY, const std::string& units = "mm");
void WriteTrcFile(const std::string& path, const MarkerTable& t, UpAxis up = UpAxis::kY,
                  const std::string& units = "mm");

struct TimeSeries {
  std::string name;
  std::vector<std::string> labels;  // columns after "time"
  std::vector<double> time;
  Eigen::MatrixXd data;  // rows × labels
  bool in_degrees = false;
  std::vector<std::pair<std::string, std::string>> metadata;  // other key=value header lines

  int num_rows() const { return static_cast<int>(time.size()); }
  int Column(const std::string& label) const;  // -1 if absent
};

// MOT/STO: header lines up to "endheader" (name, key=value: nRows, nColumns, inDegrees, …),
// then "time <labels>", then rows of numbers. nRows/nColumns, when present, must match.
TimeSeries ReadStorage(std::istream& in, const std::string& source);
TimeSeries ReadStorageFile(const std::string& path);
void WriteStorage(std::ostream& out, const TimeSeries& t);
void WriteStorageFile(const std::string& path, const TimeSeries& t);

}  // namespace myolive::files
