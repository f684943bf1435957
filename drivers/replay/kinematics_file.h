// Kinematics as an STO: one column per coordinate (the model's names, radians and metres),
// "<name>_u" for ż and "<name>_udot" for z̈, myolive's z-up axes.
#pragma once

#include <Eigen/Core>

#include "server/biomech/model.h"
#include "formats/opensim_files.h"

namespace myolive::replay {

files::TimeSeries KinematicsToStorage(const biomech::Model& model, const std::vector<double>& time,
                                      const Eigen::MatrixXd& z, const Eigen::MatrixXd& zd,
                                      const Eigen::MatrixXd& zdd);

struct Kinematics {
  std::vector<double> time;
  Eigen::MatrixXd z, zd, zdd;  // frames × n_z
};
// Throws files::FormatError naming the first missing column; converts degrees (inDegrees=yes)
// for the angular coordinates.
Kinematics KinematicsFromStorage(const biomech::Model& model, const files::TimeSeries& sto);

}  // namespace myolive::replay
