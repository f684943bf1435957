// Force-plate data in OpenSim's ground-reaction MOT layout, one column group per plate:
//   <plate>_ground_force_vx vy vz    force on the subject, N
//   <plate>_ground_force_px py pz    point of application (centre of pressure), m
//   <plate>_ground_torque_x y z      moment about that point, N·m (free moment: z only when
//                                    loaded; all three when unloaded and the point is the centre)
// in the file's axes (OpenSim: y up), converted to the lab's z-up PlateSample here.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "server/biomech/force_plates.h"
#include "server/biomech/model.h"
#include "formats/opensim_files.h"

namespace myolive::replay {

// Rows of `samples`: frames; per plate a PlateSample. `threshold` as in CalcPlateReading.
files::TimeSeries PlateForcesToStorage(const biomech::Model& model, const std::vector<double>& time,
                                       const std::vector<std::vector<biomech::PlateSample>>& samples,
                                       files::UpAxis up = files::UpAxis::kY, double threshold = 1.0);

// Ground reactions per foot in OpenSim's naming (ground_force_r_vx …, ground_force_r_px …,
// ground_torque_r_x …; l for the second foot): per row and foot the force on it and its moment
// about the lab's origin (PlateSample), written as force, centre of pressure on the floor (z = 0;
// the origin where unloaded) and the free moment there.
files::TimeSeries FootLoadsToStorage(const std::vector<double>& time,
                                     const std::vector<std::array<biomech::PlateSample, 2>>& feet,
                                     files::UpAxis up = files::UpAxis::kY, double threshold = 1.0);

// The model's plates, found by name in the columns; throws files::FormatError naming a missing
// column.
struct PlateForces {
  std::vector<double> time;
  std::vector<std::vector<biomech::PlateSample>> samples;  // [row][plate]
  // Linear interpolation at time t (clamped at the ends); out.size() == plates.
  void At(double t, std::vector<biomech::PlateSample>* out) const;
};
PlateForces PlateForcesFromStorage(const biomech::Model& model, const files::TimeSeries& mot,
                                   files::UpAxis up = files::UpAxis::kY);

// Ground reactions per foot as OpenSim users have them: for each load a force (<id>vx vy vz, N),
// its point (<id with p for v>px py pz, m) and a torque about it (<id with torque for force,
// without the v>x y z, N·m), in ground axes — e.g. ground_force_vx / ground_force_px /
// ground_torque_x, 1_ground_force_vx, ground_force_r_vx / ground_torque_r_x, r_ground_force_vx.
// The foot of each load: from OpenSim's ExternalLoads XML when given (`external_loads`: each
// ExternalForce's applied_to_body, …_r / …_l or right / left in its name, and its identifiers),
// else from the names (_r_ or r_ → right, _l_ or l_ → left); a load of unknown foot is
// assigned like a plate. The loads become `plates` (ForcePlate::foot set where known, origin
// at the lab's origin, a 2 m square on the floor) with their samples. Throws files::FormatError
// naming what is missing or unsupported.
struct GroundLoads {
  std::vector<biomech::ForcePlate> plates;
  PlateForces forces;
};
GroundLoads GroundLoadsFromStorage(const biomech::Model& model, const files::TimeSeries& mot,
                                   files::UpAxis up = files::UpAxis::kY,
                                   const std::string& external_loads = "");
// The same with the ExternalLoads document given as text (`source` names it in errors).
GroundLoads GroundLoadsFromXmlText(const biomech::Model& model, const files::TimeSeries& mot, files::UpAxis up,
                                   const std::string& xml, const std::string& source);
// Whether `mot` has the model's plate columns (PlateForcesFromStorage applies).
bool HasPlateColumns(const biomech::Model& model, const files::TimeSeries& mot);

}  // namespace myolive::replay
