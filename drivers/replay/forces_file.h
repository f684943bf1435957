// Force-plate data in OpenSim's ground-reaction MOT layout, one column group per plate:
//   <plate>_ground_force_vx vy vz    force on the subject, N
//   <plate>_ground_force_px py pz    point of application (centre of pressure), m
//   <plate>_ground_torque_x y z      moment about that point, N·m (free moment: z only when
//                                    loaded; all three when unloaded and the point is the centre)
// in the file's axes (OpenSim: y up), converted to the lab's z-up PlateSample here.
#pragma once

#include <vector>

#include "server/biomech/force_plates.h"
#include "server/biomech/model.h"
#include "storage/opensim_files.h"

namespace myolive::replay {

// Rows of `samples`: frames; per plate a PlateSample. `threshold` as in CalcPlateReading.
files::TimeSeries PlateForcesToStorage(const biomech::Model& model, const std::vector<double>& time,
                                       const std::vector<std::vector<biomech::PlateSample>>& samples,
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

}  // namespace myolive::replay
