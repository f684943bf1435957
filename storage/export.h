// Exports of a recorded trial (storage issue, section 5): markers as TRC or CSV; kinematics,
// torques, ground reactions and muscle activations as MOT/STO (OpenSim's header rules) or CSV;
// the gait tables as CSV (gait_tables.h): steps (the frames' complete strides) and cycles (each
// plausible stride's clinical variables normalised to 0–100 % of its cycle, from the frames);
// the whole take as C3D (labeled markers in mm, the plates as TYPE-2 analog channels at the
// camera rate, the trial's events), which drivers/replay/c3d_trial.h reads back equal.
// Every file states its conventions (frames, signs, units, normalisation) and its provenance
// (subject, mass, scale factors, model, protocol, filter, software version) in its header.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "formats/c3d.h"
#include "storage/database.h"
#include "formats/opensim_files.h"

namespace myolive::storage {

enum class ExportWhat { kMarkers, kKinematics, kTorques, kGrf, kMuscles, kClinical, kSteps, kCycles };
enum class ExportFormat { kCsv, kTrc, kMot, kSto, kC3d };
// Throw std::invalid_argument naming the accepted values.
ExportWhat ParseExportWhat(const std::string& s);
ExportFormat ParseExportFormat(const std::string& s);

// Names from the model the trial was recorded with.
struct ExportNames {
  std::vector<std::string> coordinates, efforts, muscles, markers, feet;
  // The clinical variables' Plug-in Gait ids ("RKneeAngles_X") and units ("deg", "N*m/kg",
  // "W/kg"), in Frame.clinical's order.
  std::vector<std::string> clinical, clinical_units;
  struct Plate {  // lab axes, m: the model's plate (ẑ up; biomech::CalcPlateFrame)
    std::array<Eigen::Vector3d, 4> corners;  // C3D order
    Eigen::Vector3d origin = Eigen::Vector3d::Zero(), center = Eigen::Vector3d::Zero();
    Eigen::Matrix3d R_WP = Eigen::Matrix3d::Identity();
  };
  std::vector<Plate> plates;  // the recorded RawFrame plates, in order
  std::string software = "myolive 0.1.0";
};

struct ExportOptions {
  ExportWhat what = ExportWhat::kKinematics;
  ExportFormat format = ExportFormat::kSto;
  bool per_kg = false;  // torques in N·m/kg (the trial's subject mass)
  double from = -1e300, to = 1e300;  // s: the frames with from ≤ time ≤ to
  int64_t max_frames = 0;  // an export is built whole: more frames than this throw std::length_error (0: any)
};

// Clinical variables stored as Plug-in Gait points: `values` frames × ids (NaN: none that
// frame), ids "RKneeAngles_X" … with units "deg", "N*m/kg", "W/kg".
struct ClinicalPoints {
  std::vector<std::string> ids, units;
  Eigen::MatrixXd values;
};

// A take as C3D (what `format=c3d` and `synth` write): markers (m, lab axes, NaN: unseen) in mm;
// each plate a TYPE-2 platform described in its own z-down axes, the six channels (N, N·mm) the
// reaction on the subject as C3D files carry it, from `plate_samples` (frames × 6 per plate:
// force, moment about the plate's origin, lab axes); events (context "Right"/"Left" for the gait
// events, Vicon's "Foot Strike"/"Foot Off"; empty for the trial's own). With `clinical`: after the
// markers, a point per output as Vicon's Plug-in Gait writes them (RKneeAngles in deg,
// RKneeMoment in N·mm/kg, RKneePower in W/kg in Z), listed in POINT:ANGLES, MOMENTS and POWERS
// with POINT:ANGLE_UNITS, MOMENT_UNITS and POWER_UNITS.
std::string TakeToC3d(const files::MarkerTable& markers, const std::vector<ExportNames::Plate>& plates,
                      const Eigen::MatrixXd& plate_samples,
                      const std::vector<files::C3dEvent>& events = {},
                      const ClinicalPoints* clinical = nullptr);

// The file's content. Throws std::invalid_argument (no such trial, a format that does not fit).
std::string ExportTrial(Database& db, int64_t trial, const ExportNames& names, const ExportOptions& o);
// A file name for it, e.g. "trial-3-torques.sto".
std::string ExportFileName(int64_t trial, const ExportOptions& o);

}  // namespace myolive::storage
