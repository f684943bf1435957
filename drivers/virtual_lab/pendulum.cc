#include "drivers/virtual_lab/pendulum.h"

#include <cmath>

namespace myolive::vlab {

using Eigen::Vector3d;

namespace {
double CrossY(const Vector3d& r, const Vector3d& f) { return r.z() * f.x() - r.x() * f.z(); }
}  // namespace

PendulumState PendulumAt(const PendulumParams& p, double t) {
  const double L = p.L, w = p.omega;
  const double th = p.Theta * std::sin(w * t), thd = p.Theta * w * std::cos(w * t),
               thdd = -p.Theta * w * w * std::sin(w * t);
  const double y0 = 2 * L * std::cos(th), y0d = -2 * L * std::sin(th) * thd,
               y0dd = -2 * L * (std::cos(th) * thd * thd + std::sin(th) * thdd);
  PendulumState s;
  s.z << 0, y0, th, th;
  s.zd << 0, y0d, thd, thd;
  s.zdd << 0, y0dd, thdd, thdd;
  const double s1 = std::sin(th), c1 = std::cos(th);  // θ1 = θ2 = θ
  // Unit vectors along the segments and their second time derivatives.
  const Vector3d u1(s1, 0, -c1), u2(-s1, 0, -c1);
  const Vector3d u1dd = thdd * Vector3d(c1, 0, s1) + thd * thd * Vector3d(-s1, 0, c1);
  const Vector3d u2dd = thdd * Vector3d(-c1, 0, s1) + thd * thd * Vector3d(s1, 0, c1);
  const Vector3d p0(0, 0, y0), p1 = p0 + L * u1, p2 = p1 + L * u2;
  const Vector3d G1 = p0 + 0.5 * L * u1, G2 = p1 + 0.5 * L * u2;
  const Vector3d a0(0, 0, y0dd), aG1 = a0 + 0.5 * L * u1dd, a1 = a0 + L * u1dd,
                 aG2 = a1 + 0.5 * L * u2dd;
  // Rotation about +y: u1 = Ry(−θ1)(0,0,−1), u2 = Ry(θ2)(0,0,−1).
  const double alpha1 = -thdd, alpha2 = thdd;
  const double I1 = p.m1 * L * L / 12, I2 = p.m2 * L * L / 12;
  const Vector3d g(0, 0, -p.g);
  // Upper segment: the lower's force F10 at joint 1 and moment −τ1; nothing at point 0.
  const Vector3d F10 = p.m1 * (aG1 - g);
  const double tau1 = CrossY(p1 - G1, F10) - I1 * alpha1;
  // Lower segment: −F10 and τ1 at joint 1, the ground's F2 and τ2 at point 2.
  const Vector3d F2 = p.m2 * (aG2 - g) + F10;
  const double tau2 = I2 * alpha2 - CrossY(p1 - G2, -F10) - CrossY(p2 - G2, F2) - tau1;
  s.T << tau1, F2.x(), F2.z(), tau2;
  s.markers = {p0 + L / 3 * u1, p0 + 2 * L / 3 * u1, p1 + L / 3 * u2, p1 + 2 * L / 3 * u2};
  return s;
}

}  // namespace myolive::vlab
