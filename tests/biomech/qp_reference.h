// Checks for the static optimization shared by its unit tests and the virtual-lab tests: the KKT
// conditions and an independent solver.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "server/biomech/static_optimization.h"

namespace myolive::testing {

struct Kkt {
  double stationarity, primal, bounds, dual_sign, complementarity;
};

// In the optimizer's scaled variables x = [F/F⁰; r/R⁰]: 2x − Aᵀy − z_l + z_u = 0, A x = T,
// 0 ≤ x_F ≤ 1, z ≥ 0, x z_l = 0, (1 − x) z_u = 0.
inline Kkt CheckKkt(const biomech::StaticOptimizer& s, const Eigen::VectorXd& T) {
  const Eigen::VectorXd& x = s.x();
  const int nF = static_cast<int>(s.z_lower().size());
  Eigen::VectorXd st = 2 * x - s.scaled_A().transpose() * s.y();
  st.head(nF) += s.z_upper() - s.z_lower();
  const auto xf = x.head(nF).array();
  return {st.lpNorm<Eigen::Infinity>(),
          (s.scaled_A() * x - T).lpNorm<Eigen::Infinity>() / (1 + T.lpNorm<Eigen::Infinity>()),
          std::max(0.0, std::max(-xf.minCoeff(), xf.maxCoeff() - 1)),
          std::max(0.0, -std::min(s.z_lower().minCoeff(), s.z_upper().minCoeff())),
          std::max((xf * s.z_lower().array()).abs().maxCoeff(),
                   ((1 - xf) * s.z_upper().array()).abs().maxCoeff())};
}

inline void ExpectKkt(const biomech::StaticOptimizer& s, const Eigen::VectorXd& T, double tol = 1e-8) {
  const Kkt k = CheckKkt(s, T);
  EXPECT_LT(k.stationarity, tol);
  EXPECT_LT(k.primal, tol);
  EXPECT_LE(k.bounds, 0.0);
  EXPECT_LE(k.dual_sign, 0.0);
  EXPECT_LT(k.complementarity, tol);
}

// The independent solver: the dual of min Σx² s.t. Ax = b, 0 ≤ x_F ≤ 1 (reserves free) is
// max_y ψ(y) with x(y) = clip(Aᵀy/2) (clipped for muscles only); ∇ψ = b − A x(y). Semismooth
// Newton: (A D Aᵀ/2) Δy = b − A x(y), D = 1 on the free set, with a backtracking line search on ψ.
inline Eigen::VectorXd DualNewton(const Eigen::MatrixXd& As, const Eigen::VectorXd& b, int nF) {
  const int n = static_cast<int>(As.cols());
  Eigen::VectorXd y = Eigen::VectorXd::Zero(As.rows());
  auto primal = [&](const Eigen::VectorXd& yy) {
    Eigen::VectorXd x = As.transpose() * yy / 2;
    x.head(nF) = x.head(nF).cwiseMax(0.0).cwiseMin(1.0);
    return x;
  };
  auto psi = [&](const Eigen::VectorXd& yy) {  // the Lagrangian at x(y)
    const Eigen::VectorXd x = primal(yy);
    return x.squaredNorm() - yy.dot(As * x - b);
  };
  for (int it = 0; it < 200; ++it) {
    const Eigen::VectorXd x = primal(y);
    const Eigen::VectorXd g = b - As * x;
    if (g.lpNorm<Eigen::Infinity>() < 1e-13 * (1 + b.lpNorm<Eigen::Infinity>())) break;
    Eigen::VectorXd d(n);
    const Eigen::VectorXd v = As.transpose() * y / 2;
    for (int i = 0; i < n; ++i) d[i] = (i >= nF || (v[i] > 0 && v[i] < 1)) ? 0.5 : 0.0;
    const Eigen::VectorXd dy = (As * d.asDiagonal() * As.transpose()).ldlt().solve(g);
    double t = 1;
    const double p0 = psi(y);
    while (t > 1e-12 && psi(y + t * dy) < p0 + 1e-4 * t * g.dot(dy)) t /= 2;
    y += t * dy;
  }
  return primal(y);
}

}  // namespace myolive::testing
