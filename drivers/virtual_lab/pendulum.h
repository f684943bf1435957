// The 2025 paper's double pendulum (§3, Eqs. 28–31, Table 1), in closed form: a planar model
// of a squatting leg in myolive's x–z plane (x forward, z up). z = [x0, y0, θ1, θ2]: the upper
// point 0 (x0 forward, y0 up) and the absolute angles of the upper (0→1) and lower (1→2)
// segments from the vertical, point 2 on the ground at the origin. Motion (Eq. 29):
// x0 = 0, y0 = 2L cos(Θ sin ωt), θ1 = θ2 = Θ sin ωt. Uniform rods.
// Efforts (Eq. 30) T = [τ1, F2x, F2y, τ2]: τ1 the moment of the upper segment on the lower at
// joint 1, F2 and τ2 the ground's force and moment on the lower segment at point 2 (the force
// plate's measurement); moments positive about +y (our lateral axis, pointing left).
#pragma once

#include <Eigen/Core>
#include <array>

namespace myolive::vlab {

struct PendulumParams {  // Table 1
  double m1 = 50, m2 = 25;  // kg, upper and lower segment
  double L = 0.85;          // m
  double Theta = 0.9;       // rad
  double omega = 3.14159265358979323846;  // rad/s
  double g = 9.81;
};

struct PendulumState {
  Eigen::Vector4d z, zd, zdd;
  Eigen::Vector4d T;                      // τ1, F2x, F2y, τ2
  std::array<Eigen::Vector3d, 4> markers;  // at 1/3 and 2/3 of each segment, world
};

PendulumState PendulumAt(const PendulumParams& p, double t);

}  // namespace myolive::vlab
