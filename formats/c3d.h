// C3D, the biomechanics lab's binary format (c3d.org's format description): a 512-byte header,
// a parameter section of groups and parameters, then frames of 3-D points and analog samples.
// Read: Intel, DEC (VAX floats) and SGI/MIPS (big-endian) processor formats; integer storage
// (scaled by POINT:SCALE) and floating point; point residuals and invalid points; ANALOG:SCALE,
// OFFSET, GEN_SCALE and signed/unsigned words; FORCE_PLATFORM types 1–4; events from the EVENT
// group or, failing that, the header. Written: any of the three formats, float or integer.
// Values are kept in the file's units and axes here; drivers/replay/c3d_trial.h converts.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "formats/opensim_files.h"

namespace myolive::files {

enum class C3dProcessor { kIntel = 84, kDec = 85, kSgi = 86 };

// One parameter, with its values decoded: `numbers` for integer/byte/float data, `strings` for
// character data (dims[0] is the string length; one string per remaining element, trailing
// blanks removed). `dims` as stored (Fortran order: the first index varies fastest).
struct C3dParameter {
  std::string group, name, description;
  int type = 0;  // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  std::vector<double> numbers;
  std::vector<std::string> strings;
};

struct C3dForcePlate {
  int type = 0;                          // 1, 2, 3 (Kistler, 8 channels) or 4 (6×6 CAL_MATRIX)
  std::vector<int> channels;             // 0-based analog channels, in the type's order
  std::array<Eigen::Vector3d, 4> corners;  // lab, point units, C3D order (+x+y, −x+y, −x−y, +x−y)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // plate axes, point units, as stored
  Eigen::MatrixXd cal;                   // type 4: 6×6 outputs = cal · inputs; else empty
  // Moment outputs → N·m: from the channels' units (types 1, 2) or the point units (3, 4).
  // A unit that cannot be right — moments over 5 m × the largest force, as in Vicon 370 files
  // labelled "Nm" that hold N·mm — is taken as N·mm, with a warning.
  double moment_to_si = 1e-3;
  // Per channel, subtracted before the plate's maths: the mean over the frames FORCE_PLATFORM:ZERO
  // names (1-based, first ≤ last; "0 0" or a range outside the file: none).
  std::vector<double> baseline;
};

struct C3dEvent {
  std::string context, label;
  double time = 0;  // s
};

struct C3dFile {
  C3dProcessor processor = C3dProcessor::kIntel;
  bool float_storage = true;
  double point_scale = -1;     // POINT:SCALE (negative: floating-point storage)
  double point_rate = 0;       // Hz
  int analog_per_frame = 0;    // analog samples per point frame
  int first_frame = 1;         // 1-based frame number of the first stored frame
  std::string point_units = "mm";
  std::vector<std::string> point_labels, point_descriptions;
  // frames × 3·points in point units, NaN where the point is invalid (negative residual word).
  Eigen::MatrixXd points;
  // frames × points: the residual in point units; -1 where invalid.
  Eigen::MatrixXd residuals;
  std::vector<std::string> analog_labels, analog_units;
  // (frames · analog_per_frame) × channels, in the channels' units (scale and offset applied).
  Eigen::MatrixXd analog;
  std::vector<C3dForcePlate> plates;
  std::vector<C3dEvent> events;
  // Written: further string parameters of the POINT group, e.g. Vicon's ANGLES, ANGLE_UNITS,
  // MOMENTS, MOMENT_UNITS, POWERS, POWER_UNITS for model outputs stored as points.
  std::vector<std::pair<std::string, std::vector<std::string>>> point_strings;
  std::vector<C3dParameter> parameters;  // read: everything, in file order
  std::vector<std::string> warnings;     // readable oddities the reader corrected

  int num_frames() const { return static_cast<int>(points.rows()); }
  int num_points() const { return static_cast<int>(point_labels.size()); }
  int num_analog() const { return static_cast<int>(analog.cols()); }
  double analog_rate() const { return point_rate * analog_per_frame; }
  // nullptr when absent; names are compared case-insensitively.
  const C3dParameter* Find(std::string_view group, std::string_view name) const;
  // Index of a point label: an exact match, else a match without the "Subject:" prefix that
  // Vicon writes; -1 if absent.
  int Point(std::string_view label) const;
};

// "LASI" of "A22:LASI".
std::string_view WithoutSubject(std::string_view label);

// Throws FormatError naming `source` and what is wrong: truncated sections, bad keys or
// processor bytes, counts that do not fit the file, NaN scales, oversized dimensions.
C3dFile ReadC3d(std::string_view bytes, const std::string& source);
C3dFile ReadC3dFile(const std::string& path);

// A plate's wrench at one analog sample, in the plate's axes and SI units (N; N·m about the
// plate's origin): the force the subject applies to the plate, as the plate measures it.
// Type 1 (COP given) is converted to the moment about the origin; moments are scaled by the
// plate's moment_to_si.
struct C3dWrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
};
C3dWrench PlateWrench(const C3dFile& file, int plate, int sample);

// The file with the given content: POINT, ANALOG, FORCE_PLATFORM, EVENT and TRIAL groups are
// written from the fields above (`point_strings` too; `parameters` is not written). Throws std::invalid_argument
// on inconsistent sizes or more than 65535 frames or points.
std::string WriteC3d(const C3dFile& file);
void WriteC3dFile(const std::string& path, const C3dFile& file);

}  // namespace myolive::files
