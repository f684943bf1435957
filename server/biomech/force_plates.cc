#include "server/biomech/force_plates.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace myolive::biomech {

PlateFrame CalcPlateFrame(const ForcePlate& p) {
  const auto& C = p.corners;
  const Eigen::Vector3d x = ((C[0] - C[1]) + (C[3] - C[2])).normalized();
  Eigen::Vector3d y = (C[0] - C[3]) + (C[1] - C[2]);
  y = (y - y.dot(x) * x).normalized();
  PlateFrame f;
  f.R_WP << x, y, x.cross(y);
  f.center_W = 0.25 * (C[0] + C[1] + C[2] + C[3]);
  return f;
}

bool OverPlate(const ForcePlate& p, const Eigen::Vector3d& x) {
  const PlateFrame f = CalcPlateFrame(p);
  const Eigen::Vector3d l = f.R_WP.transpose() * (x - f.center_W);
  double hx = 0, hy = 0;
  for (const Eigen::Vector3d& c : p.corners) {
    const Eigen::Vector3d lc = f.R_WP.transpose() * (c - f.center_W);
    hx = std::max(hx, std::abs(lc.x())), hy = std::max(hy, std::abs(lc.y()));
  }
  return std::abs(l.x()) <= hx && std::abs(l.y()) <= hy;
}

ForcePlate FacingUp(ForcePlate p) {
  if (CalcPlateFrame(p).R_WP(2, 2) < 0) std::reverse(p.corners.begin(), p.corners.end());
  return p;
}

CenterOfPressure CalcCenterOfPressure(const Eigen::Vector3d& F_W, const Eigen::Vector3d& M_WO,
                                      const Eigen::Vector3d& O_W, const Eigen::Matrix3d& R_WP,
                                      double h) {
  // In plane axes: M = a × F + (0, 0, τ) with a = (a_x, a_y, h).
  const Eigen::Vector3d F = R_WP.transpose() * F_W, M = R_WP.transpose() * M_WO;
  const double ax = (h * F.x() - M.y()) / F.z();
  const double ay = (M.x() + h * F.y()) / F.z();
  return {O_W + R_WP * Eigen::Vector3d(ax, ay, h), M.z() - ax * F.y() + ay * F.x()};
}

PlateReading CalcPlateReading(const ForcePlate& plate, const PlateSample& s, double threshold) {
  const PlateFrame frame = CalcPlateFrame(plate);
  PlateReading r;
  r.normal_force = s.f_W.dot(frame.R_WP.col(2));
  r.loaded = r.normal_force > threshold;
  if (!r.loaded) {
    r.cop_W = frame.center_W;
    return r;
  }
  // The surface lies h above the origin along ẑ.
  const double h = (frame.center_W - plate.origin).dot(frame.R_WP.col(2));
  const CenterOfPressure cop = CalcCenterOfPressure(s.f_W, s.n_WO, plate.origin, frame.R_WP, h);
  r.cop_W = cop.point;
  r.free_moment = cop.free_moment;
  return r;
}

void AssignPlatesToFeet(const Model& model, const KinematicsWorkspace& kin,
                        const PlateSample* samples, int n, double threshold,
                        PlateAssignment* a, std::vector<BodyWrench>* external) {
  assert(n <= kMaxPlates && n == static_cast<int>(model.force_plates.size()));
  const int nf = static_cast<int>(model.feet.size());
  for (int f = 0; f < nf; ++f) (*external)[model.feet[f]] = BodyWrench();
  a->num_plates = n;
  std::array<int, kMaxPlates> order{};
  for (int i = 0; i < n; ++i) {
    a->reading[i] = CalcPlateReading(model.force_plates[i], samples[i], threshold);
    a->foot[i] = -1;
    // Insertion by decreasing normal force.
    int j = i;
    while (j > 0 && a->reading[order[j - 1]].normal_force < a->reading[i].normal_force) {
      order[j] = order[j - 1];
      --j;
    }
    order[j] = i;
  }
  if (nf == 0) return;
  auto nearest = [&](const Eigen::Vector3d& p) {
    int best = 0;
    double d_best = INFINITY;
    for (int f = 0; f < nf; ++f) {
      const double d = (CenterOfGravity(model, kin, model.feet[f]) - p).squaredNorm();
      if (d < d_best) d_best = d, best = f;
    }
    return best;
  };
  int assigned = 0;  // plates assigned by the paper's steps so far
  int first = -1;    // the foot of the first of them
  for (int k = 0; k < n; ++k) {
    const int plate = order[k];
    const int fixed = model.force_plates[plate].foot;
    if (fixed >= 0 && fixed < nf) {
      a->foot[plate] = fixed;
    } else {
      a->foot[plate] = assigned == 1 && nf == 2 ? 1 - first  // the remaining foot
                                                : nearest(a->reading[plate].cop_W);
      if (assigned++ == 0) first = a->foot[plate];
    }
    const int body = model.feet[a->foot[plate]];
    const Eigen::Vector3d G = CenterOfGravity(model, kin, body);
    BodyWrench& w = (*external)[body];
    w.f_W += samples[plate].f_W;
    w.n_WG += samples[plate].n_WO + (model.force_plates[plate].origin - G).cross(samples[plate].f_W);
  }
}

void SolveInverseDynamicsWithPlates(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& z,
                                    const Eigen::Ref<const Eigen::VectorXd>& zdot,
                                    const Eigen::Ref<const Eigen::VectorXd>& zddot,
                                    const PlateSample* samples, int num_samples,
                                    KinematicsWorkspace* kin, DynamicsWorkspace* dyn,
                                    PlateAssignment* assignment, double threshold) {
  CalcBodyPoses(model, z, kin);
  CalcBodyVelocities(model, zdot, kin);
  for (BodyWrench& w : dyn->external) w = BodyWrench();
  if (num_samples > 0 && num_samples == static_cast<int>(model.force_plates.size()))
    AssignPlatesToFeet(model, *kin, samples, num_samples, threshold, assignment, &dyn->external);
  SolveInverseDynamics(model, *kin, zdot, zddot, dyn);
}

}  // namespace myolive::biomech
