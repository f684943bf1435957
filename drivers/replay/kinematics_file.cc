#include "drivers/replay/kinematics_file.h"

#include <cmath>

namespace myolive::replay {

namespace {
const char* kSuffix[3] = {"", "_u", "_udot"};

// Translations of a free joint are lengths; every other coordinate is an angle.
bool IsAngle(const biomech::Model& m, int j) {
  const biomech::Body& b = m.bodies[m.dof_body[j]];
  return !(b.joint == biomech::JointType::kFree && j - b.first_dof < 3);
}
}  // namespace

files::TimeSeries KinematicsToStorage(const biomech::Model& model, const std::vector<double>& time,
                                      const Eigen::MatrixXd& z, const Eigen::MatrixXd& zd,
                                      const Eigen::MatrixXd& zdd) {
  files::TimeSeries t;
  t.name = "kinematics";
  t.time = time;
  const int nz = model.num_dofs;
  for (const char* s : kSuffix)
    for (const auto& n : model.dof_names) t.labels.push_back(n + s);
  t.data.resize(time.size(), 3 * nz);
  t.data << z, zd, zdd;
  t.metadata = {{"axes", "myolive: x forward, y left, z up"}, {"units", "m, rad, s"}};
  return t;
}

Kinematics KinematicsFromStorage(const biomech::Model& model, const files::TimeSeries& sto) {
  const int nz = model.num_dofs, n = sto.num_rows();
  Kinematics k;
  k.time = sto.time;
  Eigen::MatrixXd* out[3] = {&k.z, &k.zd, &k.zdd};
  for (int d = 0; d < 3; ++d) {
    out[d]->resize(n, nz);
    for (int j = 0; j < nz; ++j) {
      const std::string label = model.dof_names[j] + kSuffix[d];
      const int c = sto.Column(label);
      if (c < 0) throw files::FormatError("kinematics file: no column '" + label + "'");
      out[d]->col(j) = sto.data.col(c);
      if (sto.in_degrees && IsAngle(model, j)) out[d]->col(j) *= M_PI / 180;
    }
  }
  return k;
}

}  // namespace myolive::replay
