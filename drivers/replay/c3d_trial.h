// A C3D recording in myolive's terms: markers in metres and z-up lab axes, the force plates'
// geometry as the model's ForcePlate, and per frame the plates' ground reactions on the subject.
//
// Plate conventions (c3d.org; PROTOCOLS.md §Force plates): plate axes x̂, ŷ from the corners,
// ẑ = x̂ × ŷ (down in every file we have); ORIGIN is the vector from the transducer origin to
// the centre of the working surface in plate axes, so its z is negative — files that store it
// positive (older AMTI sheets, c3d.org's gait samples) have the sign of z flipped back. Sign of
// the wrench, measured: in all 16 files of c3d.org's suite and BTK's (Vicon, Motion Analysis,
// IST; AMTI and Kistler; types 2, 3, 4) Fz is negative under load in those z-down axes, i.e.
// R·F points up: the channels carry the reaction on the subject (AMTI's "GRF = −F" is already
// applied by the writers). So the sample on the subject is +R·F and +R·M; moments are about the
// transducer origin (types 1, 2, 4) or the surface centre (type 3, whose formulas include az0).
#pragma once

#include <map>
#include <vector>

#include "server/biomech/force_plates.h"
#include "server/biomech/joint_centres.h"
#include "formats/c3d.h"
#include "formats/opensim_files.h"

namespace myolive::replay {

struct C3dTrial {
  // The points without the model outputs (angles, forces, …), labels without "Subject:".
  files::MarkerTable markers;
  std::vector<biomech::ForcePlate> plates;
  // [frame][plate], the sample at the frame's time (analog sample 0 of the frame).
  std::vector<std::vector<biomech::PlateSample>> samples;
  double analog_rate = 0;
  files::UpAxis file_up = files::UpAxis::kZ;
  // The subject measurements a Vicon file carries (PROCESSING group, numeric parameters by
  // name: Bodymass, Height, LLegLength, RKneeWidth, …); body_mass from Bodymass (0: absent).
  std::map<std::string, double> processing;
  double body_mass = 0;
};

// The subject measurements of a Plug-in Gait PROCESSING group (LegLength, KneeWidth,
// AnkleWidth, AsisTrocanterDistance per side, InterAsisDistance, MarkerDiameter; millimetres in
// the file, metres here; absent: 0).
biomech::SubjectMeasurements PlugInGaitMeasurements(const C3dTrial& trial);

// The file's vertical axis from POINT:Y_SCREEN ("+Y": y up; anything else: z up).
files::UpAxis C3dUpAxis(const files::C3dFile& f);

// Point labels that the file lists as model outputs (POINT:ANGLES, FORCES, MOMENTS, POWERS,
// SCALARS, REACTIONS), which are not markers.
std::vector<std::string> C3dModelOutputs(const files::C3dFile& f);

C3dTrial ToTrial(const files::C3dFile& f);

// The camera points of a C3D trial's markers: the protocol's markers and unlabeled
// reconstructions (Vicon's "*12"), not the virtual points a processing model added (segment
// axes such as PELO) — what cameras would stream live.
files::MarkerTable CameraPoints(const files::MarkerTable& all, const biomech::Model& model);

// One plate sample (analog row) of plate p on the subject, in the trial's lab axes.
biomech::PlateSample PlateSampleAt(const files::C3dFile& f, int plate, int row);

// The plate's geometry in the lab (metres, z up), corners ordered so that ẑ points up.
biomech::ForcePlate PlateGeometry(const files::C3dFile& f, int plate);

}  // namespace myolive::replay
