// Rz(γ)Ry(β)Rx(α) with q = [α, β, γ] and its coordinate axes in the parent frame (for the
// absolute Euler angles of spherical and free joints: the world): e_α = Rz Ry x (= first column
// of R), e_β = Rz y, e_γ = z. A template for the scalar type, so that the dynamics' derivatives
// (dynamics_derivatives.cc) differentiate the same formulas the kinematics use.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace myolive::biomech {

template <class S, class Axes>
void EulerZYXWithAxes(const S* q, Eigen::Matrix<S, 3, 3>* R, Axes* e, int col) {
  using std::cos;
  using std::sin;
  const S ca = cos(q[0]), sa = sin(q[0]);
  const S cb = cos(q[1]), sb = sin(q[1]);
  const S cg = cos(q[2]), sg = sin(q[2]);
  *R << cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa,  //
      sg * cb, sg * sb * sa + cg * ca, sg * sb * ca - cg * sa,    //
      -sb, cb * sa, cb * ca;
  if (e) {
    e->col(col) = R->col(0);
    e->col(col + 1) << -sg, cg, S(0);
    e->col(col + 2) << S(0), S(0), S(1);
  }
}

// The inverse: q = [α, β, γ] with R = Rz(γ)Ry(β)Rx(α) (β in [−π/2, π/2]).
inline Eigen::Vector3d EulerZYXAngles(const Eigen::Matrix3d& R) {
  return {std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)), std::atan2(R(1, 0), R(0, 0))};
}

}  // namespace myolive::biomech
