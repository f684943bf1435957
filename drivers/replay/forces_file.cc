#include "drivers/replay/forces_file.h"

#include <algorithm>

namespace myolive::replay {

using Eigen::Vector3d;

namespace {
const char* kSuffix[9] = {"_ground_force_vx", "_ground_force_vy", "_ground_force_vz",
                          "_ground_force_px", "_ground_force_py", "_ground_force_pz",
                          "_ground_torque_x", "_ground_torque_y", "_ground_torque_z"};
}

files::TimeSeries PlateForcesToStorage(const biomech::Model& model, const std::vector<double>& time,
                                       const std::vector<std::vector<biomech::PlateSample>>& samples,
                                       files::UpAxis up, double threshold) {
  const int np = static_cast<int>(model.force_plates.size());
  files::TimeSeries t;
  t.name = "ground_reactions";
  t.time = time;
  for (const auto& p : model.force_plates)
    for (const char* s : kSuffix) t.labels.push_back(p.name + s);
  t.data.resize(time.size(), 9 * np);
  for (size_t r = 0; r < time.size(); ++r) {
    for (int j = 0; j < np; ++j) {
      const biomech::PlateSample& s = samples[r][j];
      const biomech::PlateReading rd = biomech::CalcPlateReading(model.force_plates[j], s, threshold);
      const Vector3d torque = s.n_WO - (rd.cop_W - model.force_plates[j].origin).cross(s.f_W);
      t.data.row(r).segment<3>(9 * j) = files::ToFileAxes(s.f_W, up).transpose();
      t.data.row(r).segment<3>(9 * j + 3) = files::ToFileAxes(rd.cop_W, up).transpose();
      t.data.row(r).segment<3>(9 * j + 6) = files::ToFileAxes(torque, up).transpose();
    }
  }
  t.metadata = {{"units", "N, m, N*m"}};
  return t;
}

PlateForces PlateForcesFromStorage(const biomech::Model& model, const files::TimeSeries& mot,
                                   files::UpAxis up) {
  const int np = static_cast<int>(model.force_plates.size());
  std::vector<int> col(9 * np);
  for (int j = 0; j < np; ++j)
    for (int c = 0; c < 9; ++c) {
      const std::string label = model.force_plates[j].name + kSuffix[c];
      col[9 * j + c] = mot.Column(label);
      if (col[9 * j + c] < 0)
        throw files::FormatError("forces file: no column '" + label + "' for plate " +
                                 model.force_plates[j].name);
    }
  PlateForces out;
  out.time = mot.time;
  out.samples.resize(mot.num_rows(), std::vector<biomech::PlateSample>(np));
  for (int r = 0; r < mot.num_rows(); ++r)
    for (int j = 0; j < np; ++j) {
      auto v = [&](int c) {
        return files::FromFileAxes(Vector3d(mot.data(r, col[9 * j + c]), mot.data(r, col[9 * j + c + 1]),
                                            mot.data(r, col[9 * j + c + 2])),
                                   up);
      };
      biomech::PlateSample& s = out.samples[r][j];
      s.f_W = v(0);
      s.n_WO = (v(3) - model.force_plates[j].origin).cross(s.f_W) + v(6);
    }
  return out;
}

void PlateForces::At(double t, std::vector<biomech::PlateSample>* out) const {
  if (time.empty()) return;
  const auto it = std::lower_bound(time.begin(), time.end(), t);
  if (it == time.begin() || it == time.end()) {
    *out = samples[it == time.begin() ? 0 : time.size() - 1];
    return;
  }
  const size_t i = it - time.begin();
  const double u = (t - time[i - 1]) / (time[i] - time[i - 1]);
  out->resize(samples[i].size());
  for (size_t j = 0; j < samples[i].size(); ++j) {
    (*out)[j].f_W = (1 - u) * samples[i - 1][j].f_W + u * samples[i][j].f_W;
    (*out)[j].n_WO = (1 - u) * samples[i - 1][j].n_WO + u * samples[i][j].n_WO;
  }
}

}  // namespace myolive::replay
