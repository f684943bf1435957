#include "studies/pendulum_study.h"

#include <Eigen/Cholesky>
#include <chrono>
#include <memory>
#include <cmath>
#include <random>

#include "drivers/virtual_lab/virtual_lab.h"
#include "server/biomech/fixed_lag_smoother.h"
#include "server/biomech/pendulum_plant.h"

namespace myolive::vlab {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

biomech::PendulumPlant PlantOf(const PendulumParams& p) { return biomech::PendulumPlant({p.m1, p.m2, p.L, p.g}); }

bool Runaway(const VectorXd& x) { return !x.allFinite() || x.head(4).cwiseAbs().maxCoeff() > 1e3; }

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

}  // namespace

PendulumSensors MakePendulumSensors(const PendulumParams& p, double rate, double duration, bool noise,
                                    const PendulumNoise& n, uint64_t seed) {
  PendulumSensors s;
  s.params = p, s.rate = rate;
  const int frames = static_cast<int>(std::floor(duration * rate + 1e-9)) + 1;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  const MatrixXd skin = noise ? SkinArtefact(frames, 8, rate, n.skin_cutoff, n.skin, rng, n.skin_zero_phase) : MatrixXd::Zero(frames, 8);
  s.markers.resize(8, frames), s.plates.resize(3, frames);
  for (int f = 0; f < frames; ++f) {
    const double t = f / rate;
    const PendulumState st = PendulumAt(p, t);
    s.time.push_back(t);
    for (int i = 0; i < 4; ++i) {
      s.markers(2 * i, f) = st.markers[i].x() + skin(f, 2 * i) + (noise ? n.camera * normal(rng) : 0);
      s.markers(2 * i + 1, f) = st.markers[i].z() + skin(f, 2 * i + 1) + (noise ? n.camera * normal(rng) : 0);
    }
    for (int j = 0; j < 3; ++j) s.plates(j, f) = st.T[1 + j] + (noise ? n.plate * normal(rng) : 0);
  }
  return s;
}

biomech::EkfDOptions PaperEkfDOptions(double rate) {
  biomech::EkfDOptions o;
  o.dt = 1 / rate;
  o.sigma_t = VectorXd::Constant(4, 2000);
  o.sigma_marker = 0.01;
  o.sigma_plate = VectorXd::Constant(3, 0.3);
  return o;
}

PendulumEstimate RunPendulumEkfD(const PendulumSensors& s, const biomech::EkfDOptions& o, int lag) {
  const biomech::PendulumPlant plant = PlantOf(s.params);
  biomech::PendulumEkfD f(plant, o);
  std::unique_ptr<biomech::FixedLagSmoother> smoother;
  if (lag > 0) smoother = std::make_unique<biomech::FixedLagSmoother>(12, lag, f.options());
  const PendulumState s0 = PendulumAt(s.params, 0);
  VectorXd T0(4), p0(12);
  T0 << 0, s.plates.col(0);
  p0 << VectorXd::Constant(4, 1e-6), VectorXd::Constant(4, 1e-4), VectorXd::Constant(4, 1e6);
  PendulumEstimate e;
  const int n = static_cast<int>(s.time.size());
  e.tau1.reserve(n), e.z.reserve(n);
  const auto start = std::chrono::steady_clock::now();
  f.Initialize(s0.z, s0.zd, T0, p0);
  for (int k = 0; k < n; ++k) {
    if (k > 0) {
      f.Predict();
      if (smoother) smoother->Predicted(f.x(), f.P(), f.SmootherTransition());
    }
    if (!f.Correct(s.markers.col(k), s.plates.col(k)) || Runaway(f.x())) {
      e.diverged = true;
      break;
    }
    e.tau1.push_back(f.T()[0]);
    e.z.push_back(f.x().head<4>());
    // Smoothed: frame k − lag's torque (the last `lag` frames keep the filter's).
    if (smoother && smoother->Corrected(f.x(), f.P()) && smoother->ready()) e.tau1[k - lag] = smoother->smoothed()[8];
  }
  e.cpu_seconds = Seconds(start);
  return e;
}

PendulumEstimate RunPendulumEkfK(const PendulumSensors& s, double sigma_a, double sigma_s) {
  const biomech::PendulumPlant plant = PlantOf(s.params);
  const double dt = 1 / s.rate, L = s.params.L;
  // x = [z, ż, z̈]; Φ and Q = σ_a² Γ Γᵀ per coordinate (2025 paper Eqs. 2–3).
  MatrixXd Phi = MatrixXd::Identity(12, 12), Q = MatrixXd::Zero(12, 12);
  const double g[3] = {0.5 * dt * dt, dt, 1};
  for (int i = 0; i < 4; ++i) {
    Phi(i, 4 + i) = dt, Phi(i, 8 + i) = 0.5 * dt * dt, Phi(4 + i, 8 + i) = dt;
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) Q(4 * a + i, 4 * c + i) = sigma_a * sigma_a * g[a] * g[c];
  }
  const PendulumState s0 = PendulumAt(s.params, 0);
  VectorXd x(12);
  x << s0.z, s0.zd, VectorXd::Zero(4);
  VectorXd p0(12);
  p0 << VectorXd::Constant(4, 1e-6), VectorXd::Constant(4, 1e-4), VectorXd::Constant(4, 1e2);
  MatrixXd P = p0.asDiagonal();
  PendulumEstimate e;
  VectorXd m(8);
  MatrixXd J(8, 4), H = MatrixXd::Zero(8, 12);
  const int n = static_cast<int>(s.time.size());
  e.tau1.reserve(n), e.z.reserve(n);
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < n; ++k) {
    if (k > 0) {
      x = Phi * x;
      P = Phi * P * Phi.transpose() + Q;
    }
    plant.Markers(x.head(4), m, J);
    H.leftCols(4) = J;
    MatrixXd S = H * P * H.transpose();
    S.diagonal().array() += sigma_s * sigma_s;
    const Eigen::LLT<MatrixXd> llt(S);
    if (llt.info() != Eigen::Success) {
      e.diverged = true;
      break;
    }
    const MatrixXd PHt = P * H.transpose();
    x += PHt * llt.solve(s.markers.col(k) - m);
    P -= PHt * llt.solve(PHt.transpose());
    if (Runaway(x)) {
      e.diverged = true;
      break;
    }
    // τ1 from the θ2 row: τ1 + τ2 − L c2 F2x + L s2 F2y = (M z̈ − Q₀)₄, the plate measured.
    const VectorXd z = x.head(4), zd = x.segment(4, 4), zdd = x.tail(4);
    const double r = (plant.MassMatrix(z) * zdd - plant.Q0(z, zd))[3];
    const double F2x = s.plates(0, k), F2y = s.plates(1, k), tau2 = s.plates(2, k);
    e.tau1.push_back(r - tau2 + L * std::cos(z[3]) * F2x - L * std::sin(z[3]) * F2y);
    e.z.push_back(z);
  }
  e.cpu_seconds = Seconds(start);
  return e;
}

double TorqueRmsPercent(const PendulumSensors& s, const PendulumEstimate& e, double delay, double from) {
  double se = 0;
  int n = 0;
  for (size_t k = 0; k < e.tau1.size(); ++k) {
    if (s.time[k] < from - 1e-9) continue;
    se += std::pow(e.tau1[k] - PendulumAt(s.params, s.time[k] - delay).T[0], 2);
    ++n;
  }
  if (e.diverged || n == 0) return NAN;
  return 100 * std::sqrt(se / n) / ((s.params.m1 + s.params.m2) * s.params.g);
}

bool LostTrack(const PendulumSensors& s, const PendulumEstimate& e, double tolerance, double from) {
  if (e.diverged) return true;
  for (size_t k = 0; k < e.z.size(); ++k)
    if (s.time[k] >= from - 1e-9 && (e.z[k] - PendulumAt(s.params, s.time[k]).z).cwiseAbs().maxCoeff() > tolerance)
      return true;
  return false;
}

double TorqueDelay(const PendulumSensors& s, const PendulumEstimate& e, double from) {
  if (!std::isfinite(TorqueRmsPercent(s, e, 0, from))) return NAN;  // diverged
  double a = -0.05, b = 0.1;
  const double r = 0.5 * (std::sqrt(5.0) - 1);
  double c = b - r * (b - a), d = a + r * (b - a);
  double fc = TorqueRmsPercent(s, e, c, from), fd = TorqueRmsPercent(s, e, d, from);
  while (b - a > 1e-5) {
    if (fc < fd) {
      b = d, d = c, fd = fc, c = b - r * (b - a), fc = TorqueRmsPercent(s, e, c, from);
    } else {
      a = c, c = d, fc = fd, d = a + r * (b - a), fd = TorqueRmsPercent(s, e, d, from);
    }
  }
  return 0.5 * (a + b);
}

}  // namespace myolive::vlab
