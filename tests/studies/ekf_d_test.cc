// EKF-D on the 2025 paper's double pendulum: the plant's forward dynamics against the
// closed-form inverse dynamics of the virtual lab (an independent formulation) and against the
// energy balance at random states; its exact Jacobians against central differences; Φ and Q_k
// against quadrature of the linear system's matrix exponential; the integrators' orders; and
// the filter recovering the knee torque.
#include <gtest/gtest.h>

#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "drivers/virtual_lab/pendulum.h"
#include "studies/pendulum_study.h"
#include "server/biomech/ekf_d.h"
#include "server/biomech/pendulum_plant.h"

namespace myolive::biomech {
namespace {

using Eigen::MatrixXd;
using Eigen::Vector4d;
using Eigen::VectorXd;

struct State {
  VectorXd z, zd, T;
};

State RandomState(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  State s{VectorXd(4), VectorXd(4), VectorXd(4)};
  s.z << 0.3 * u(rng), 1.2 + 0.3 * u(rng), 1.5 * u(rng), 1.5 * u(rng);
  s.zd << u(rng), u(rng), 4 * u(rng), 4 * u(rng);
  s.T << 200 * u(rng), 300 * u(rng), 700 + 300 * u(rng), 50 * u(rng);
  return s;
}

TEST(PendulumPlant, ForwardDynamicsInvertsTheClosedFormInverseDynamics) {
  const PendulumPlant plant;
  const vlab::PendulumParams p;
  double worst = 0;
  for (double t = 0; t <= 4; t += 0.037) {
    const vlab::PendulumState s = vlab::PendulumAt(p, t);
    VectorXd zdd(4), m(8);
    MatrixXd J(8, 4);
    plant.Accelerations(s.z, s.zd, s.T, zdd);
    worst = std::max(worst, (zdd - s.zdd).norm() / (1 + s.zdd.norm()));
    plant.Markers(s.z, m, J);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(m[2 * i], s.markers[i].x(), 1e-12);
      EXPECT_NEAR(m[2 * i + 1], s.markers[i].z(), 1e-12);
    }
  }
  EXPECT_LT(worst, 1e-12);
}

// Q₀ holds gravity and the velocity terms: żᵀ (Q₀ + ∂V/∂z) = −½ żᵀ Ṁ ż (the gyroscopic part of
// the velocity terms does no work), V the potential from the segments' centres.
TEST(PendulumPlant, VelocityTermsAreConsistentWithTheMassMatrix) {
  const PendulumPlant::Params pp;
  const PendulumPlant plant(pp);
  std::mt19937_64 rng(7);
  auto V = [&](const VectorXd& z) {
    const double h1 = z[1] - pp.L / 2 * std::cos(z[2]);
    const double h2 = z[1] - pp.L * std::cos(z[2]) - pp.L / 2 * std::cos(z[3]);
    return pp.g * (pp.m1 * h1 + pp.m2 * h2);
  };
  const double h = 1e-6;
  for (int k = 0; k < 200; ++k) {
    const State s = RandomState(rng);
    Vector4d dV;
    for (int j = 0; j < 4; ++j) {
      VectorXd a = s.z, b = s.z;
      a[j] += h, b[j] -= h;
      dV[j] = (V(a) - V(b)) / (2 * h);
    }
    const MatrixXd Mdot = (plant.MassMatrix(s.z + h * s.zd) - plant.MassMatrix(s.z - h * s.zd)) / (2 * h);
    const double lhs = s.zd.dot(plant.Q0(s.z, s.zd) + dV), rhs = -0.5 * s.zd.dot(Mdot * s.zd);
    EXPECT_NEAR(lhs, rhs, 1e-6 * (1 + std::abs(rhs)));
  }
}

TEST(PendulumPlant, JacobiansMatchCentralDifferences) {
  const PendulumPlant plant;
  std::mt19937_64 rng(11);
  double worst = 0;
  for (int k = 0; k < 200; ++k) {
    const State s = RandomState(rng);
    VectorXd zdd(4);
    MatrixXd dz(4, 4), dzd(4, 4), dT(4, 4);
    plant.Jacobians(s.z, s.zd, s.T, true, zdd, dz, dzd, dT);
    auto check = [&](const MatrixXd& D, int which, double h) {
      for (int j = 0; j < D.cols(); ++j) {
        State a = s, b = s;
        VectorXd& va = which == 0 ? a.z : which == 1 ? a.zd : a.T;
        VectorXd& vb = which == 0 ? b.z : which == 1 ? b.zd : b.T;
        va[j] += h, vb[j] -= h;
        VectorXd fa(4), fb(4);
        plant.Accelerations(a.z, a.zd, a.T, fa);
        plant.Accelerations(b.z, b.zd, b.T, fb);
        const VectorXd fd = (fa - fb) / (2 * h);
        const double rel = (D.col(j) - fd).norm() / (1 + fd.norm());
        worst = std::max(worst, rel);
        EXPECT_LT(rel, 1e-6) << "column " << j << " of " << which;
      }
    };
    check(dz, 0, 1e-5);
    check(dzd, 1, 1e-5);
    check(dT, 2, 1e-3);
    VectorXd m(8), ma(8), mb(8);
    MatrixXd J(8, 4), J0(8, 4);
    plant.Markers(s.z, m, J0);
    for (int j = 0; j < 4; ++j) {
      VectorXd a = s.z, b = s.z;
      a[j] += 1e-6, b[j] -= 1e-6;
      plant.Markers(a, ma, J), plant.Markers(b, mb, J);
      EXPECT_LT((J0.col(j) - (ma - mb) / 2e-6).norm(), 1e-8);
    }
  }
  std::printf("worst relative Jacobian error against central differences: %.2e\n", worst);
}

EkfDOptions PaperOptions() {  // Table 2
  EkfDOptions o;
  o.sigma_t = VectorXd::Constant(4, 2000);
  o.sigma_marker = 0.01;
  o.sigma_plate = VectorXd::Constant(3, 0.3);
  return o;
}

// Φ and Q_k of one prediction against ∫₀^Δt e^{Fs} Q′ e^{Fᵀs} ds by Simpson's rule (Q′ the
// effort block S) and e^{FΔt} by Eigen's MatrixFunctions.
TEST(EkfD, TransitionAndProcessNoiseMatchTheLinearSystem) {
  const PendulumPlant plant;
  const vlab::PendulumState s = vlab::PendulumAt({}, 0.7);
  for (auto lin : {EkfDLinearization::kSimplified, EkfDLinearization::kFull}) {
    for (auto tr : {EkfDTransition::kFirstOrder, EkfDTransition::kSecondOrder, EkfDTransition::kExponential}) {
      for (auto q : {EkfDProcessNoise::kFirstOrder, EkfDProcessNoise::kVanLoan}) {
        EkfDOptions o = PaperOptions();
        o.linearization = lin, o.transition = tr, o.process_noise = q;
        EkfD f(plant, o);
        f.Initialize(s.z, s.zd, s.T, VectorXd::Constant(12, 1e-4));
        f.Predict();
        // The fixed-size instantiation computes the same.
        PendulumEkfD g(plant, o);
        g.Initialize(s.z, s.zd, s.T, VectorXd::Constant(12, 1e-4));
        g.Predict();
        EXPECT_LT((MatrixXd(g.Phi()) - f.Phi()).norm(), 1e-13 * f.Phi().norm());
        EXPECT_LT((MatrixXd(g.Qk()) - f.Qk()).norm(), 1e-13 * f.Qk().norm());
        const MatrixXd F = f.F();
        const double dt = o.dt;
        const MatrixXd E = (F * dt).exp();
        const MatrixXd F2 = F * F * dt * dt;
        if (q == EkfDProcessNoise::kVanLoan || tr == EkfDTransition::kExponential) {
          EXPECT_LT((f.Phi() - E).norm(), 1e-11 * E.norm());
        } else {
          MatrixXd expected = MatrixXd::Identity(12, 12) + F * dt;
          if (tr == EkfDTransition::kSecondOrder) expected += 0.5 * F2;
          EXPECT_LT((f.Phi() - expected).norm(), 1e-13 * E.norm());
        }
        // With the simplified F, F³ = 0: the second-order series is the exponential.
        if (lin == EkfDLinearization::kSimplified) {
          EXPECT_LT((F * F * F).norm(), 1e-12);
        }
        MatrixXd Qp = MatrixXd::Zero(12, 12);
        Qp.bottomRightCorner(4, 4).diagonal().setConstant(2000.0 * 2000.0 / dt);
        const int N = 200;
        MatrixXd integral = MatrixXd::Zero(12, 12);
        for (int i = 0; i <= N; ++i) {
          const double sdt = dt * i / N;
          const MatrixXd Ps = q == EkfDProcessNoise::kVanLoan
                                  ? MatrixXd((F * sdt).exp())
                                  : MatrixXd(MatrixXd::Identity(12, 12) + F * sdt);
          const double w = (i == 0 || i == N) ? 1 : (i % 2 ? 4 : 2);
          integral += w * Ps * Qp * Ps.transpose();
        }
        integral *= dt / (3 * N);
        EXPECT_LT((f.Qk() - integral).norm(), 1e-9 * integral.norm())
            << ToString(lin) << " " << ToString(tr) << " " << ToString(q);
      }
    }
  }
}

// One step from a truth state with the efforts held: the local error against a fine RK4
// solution falls as Δt² (Euler) and Δt³ (Heun, trapezoidal rule).
TEST(EkfD, IntegratorsHaveTheirOrders) {
  const PendulumPlant plant;
  const vlab::PendulumState s = vlab::PendulumAt({}, 0.3);
  auto reference = [&](double dt) {
    VectorXd z = s.z, zd = s.zd;
    const int n = 2000;
    const double h = dt / n;
    auto f = [&](const VectorXd& a, const VectorXd& b) {
      VectorXd zdd(4);
      plant.Accelerations(a, b, s.T, zdd);
      return zdd;
    };
    for (int i = 0; i < n; ++i) {
      const VectorXd k1z = zd, k1v = f(z, zd);
      const VectorXd k2z = zd + 0.5 * h * k1v, k2v = f(z + 0.5 * h * k1z, zd + 0.5 * h * k1v);
      const VectorXd k3z = zd + 0.5 * h * k2v, k3v = f(z + 0.5 * h * k2z, zd + 0.5 * h * k2v);
      const VectorXd k4z = zd + h * k3v, k4v = f(z + h * k3z, zd + h * k3v);
      z += h / 6 * (k1z + 2 * k2z + 2 * k3z + k4z);
      zd += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    VectorXd x(8);
    x << z, zd;
    return x;
  };
  for (auto in : {EkfDIntegrator::kForwardEuler, EkfDIntegrator::kHeun, EkfDIntegrator::kTrapezoidal}) {
    double err[2];
    for (int k = 0; k < 2; ++k) {
      EkfDOptions o = PaperOptions();
      o.integrator = in;
      o.dt = k == 0 ? 0.01 : 0.005;
      EkfD f(plant, o);
      f.Initialize(s.z, s.zd, s.T, VectorXd::Constant(12, 1e-4));
      f.Predict();
      err[k] = (f.x().head(8) - reference(o.dt)).norm();
    }
    const double order = std::log2(err[0] / err[1]);
    std::printf("%s: local error %.2e at 10 ms, order %.2f\n", ToString(in).c_str(), err[0], order);
    EXPECT_NEAR(order, in == EkfDIntegrator::kForwardEuler ? 2 : 3, 0.15) << ToString(in);
  }
}

// The fixed-size filter updates one measurement at a time, the dynamic one jointly (one
// Cholesky factorization): the same estimates over a noisy take, with a marker hidden now and
// then.
TEST(EkfD, SequentialAndJointUpdatesAgree) {
  const PendulumPlant plant;
  const vlab::PendulumSensors s =
      vlab::MakePendulumSensors(vlab::PendulumParams(), 100, 4, true, vlab::PendulumNoise(), 5);
  for (auto lin : {EkfDLinearization::kSimplified, EkfDLinearization::kFull}) {
    EkfDOptions o = PaperOptions();
    o.linearization = lin;
    EkfD joint(plant, o);
    PendulumEkfD sequential(plant, o);
    const vlab::PendulumState s0 = vlab::PendulumAt({}, 0);
    VectorXd p0(12);
    p0 << VectorXd::Constant(4, 1e-6), VectorXd::Constant(4, 1e-4), VectorXd::Constant(4, 1e6);
    joint.Initialize(s0.z, s0.zd, s0.T, p0);
    sequential.Initialize(s0.z, s0.zd, s0.T, p0);
    double worst = 0;
    for (int k = 0; k < s.markers.cols(); ++k) {
      if (k > 0) joint.Predict(), sequential.Predict();
      VectorXd y = s.markers.col(k);
      if (k % 7 == 3) y.segment<2>(2 * (k % 4)).setConstant(NAN);
      ASSERT_TRUE(joint.Correct(y, s.plates.col(k)));
      ASSERT_TRUE(sequential.Correct(y, s.plates.col(k)));
      worst = std::max(worst, (VectorXd(sequential.x()) - joint.x()).cwiseAbs().cwiseQuotient(
                                  joint.x().cwiseAbs().array().max(1.0).matrix()).maxCoeff());
    }
    EXPECT_LT(worst, 1e-8) << ToString(lin);
  }
}

TEST(EkfD, RejectsInconsistentOptions) {
  const PendulumPlant plant;
  EkfDOptions o = PaperOptions();
  o.sigma_t.resize(3);
  EXPECT_THROW(EkfD(plant, o), std::invalid_argument);
  o = PaperOptions();
  o.dt = 0;
  EXPECT_THROW(EkfD(plant, o), std::invalid_argument);
  o = PaperOptions();
  o.threads = 3;
  EXPECT_THROW(EkfD(plant, o), std::invalid_argument);
  EXPECT_THROW(ParseEkfDIntegrator("rk4"), std::invalid_argument);
}

// Noise-free sensors (the filter still assumes Table 2's noise): after 0.5 s the knee torque
// follows the truth delayed by the random-walk model's lag (the paper: about 14 ms); shifted
// by that delay, the error nearly vanishes.
TEST(EkfD, RecoversTheKneeTorqueFromExactSensorsWithItsDelay) {
  const PendulumPlant plant;
  const vlab::PendulumParams p;
  EkfD f(plant, PaperOptions());
  const vlab::PendulumState s0 = vlab::PendulumAt(p, 0);
  VectorXd T0 = s0.T;
  T0[0] = 0;  // the unknown torque starts at zero
  VectorXd p0(12);
  p0 << VectorXd::Constant(4, 1e-4), VectorXd::Constant(4, 1e-2), VectorXd::Constant(4, 1e6);
  f.Initialize(s0.z, s0.zd, T0, p0);
  std::vector<double> t, tau;
  for (int k = 1; k <= 400; ++k) {
    const vlab::PendulumState s = vlab::PendulumAt(p, k * 0.01);
    f.Predict();
    VectorXd y(8);
    for (int i = 0; i < 4; ++i) y[2 * i] = s.markers[i].x(), y[2 * i + 1] = s.markers[i].z();
    ASSERT_TRUE(f.Correct(y, s.T.tail(3)));
    if (k * 0.01 >= 0.5) t.push_back(k * 0.01), tau.push_back(f.T()[0]);
  }
  auto rms = [&](double delay) {
    double se = 0;
    for (size_t i = 0; i < t.size(); ++i) se += std::pow(tau[i] - vlab::PendulumAt(p, t[i] - delay).T[0], 2);
    return 100 * std::sqrt(se / t.size()) / ((p.m1 + p.m2) * p.g);
  };
  double best = 0;
  for (double d = 0; d <= 0.05; d += 1e-4)
    if (rms(d) < rms(best)) best = d;
  std::printf("noise-free sensors: τ1 RMS error %.3f %% of weight; delay %.1f ms, %.3f %% after it\n",
              rms(0), 1e3 * best, rms(best));
  EXPECT_LT(rms(0), 2.5);
  EXPECT_GT(best, 0.008);
  EXPECT_LT(best, 0.020);
  EXPECT_LT(rms(best), 0.3);
}

// The delay removed (Fig. 5's fast end, ω = 2π): the fixed-lag smoother over 2 frames gives the
// knee torque without the filter's delay, from exact sensors (|delay| ≤ 3 ms, the raw filter's
// 12 ms), and with the paper's noise far closer to the truth than the raw filter, near the
// filter shifted by the paper's 14 ms (which needs the truth to know the shift).
TEST(EkfD, FixedLagSmootherRemovesTheTorquesDelay) {
  vlab::PendulumParams p;
  p.omega = 2 * M_PI;
  const EkfDOptions o = vlab::PaperEkfDOptions(100);
  const auto exact = vlab::MakePendulumSensors(p, 100, 4, false, {}, 0);
  const double raw_delay = vlab::TorqueDelay(exact, vlab::RunPendulumEkfD(exact, o));
  const double delay = vlab::TorqueDelay(exact, vlab::RunPendulumEkfD(exact, o, 2));
  double raw = 0, shifted = 0, smoothed = 0;
  const int runs = 10;
  for (int r = 0; r < runs; ++r) {
    const auto s = vlab::MakePendulumSensors(p, 100, 4, true, {}, 1 + r);
    const vlab::PendulumEstimate e = vlab::RunPendulumEkfD(s, o), es = vlab::RunPendulumEkfD(s, o, 2);
    raw += vlab::TorqueRmsPercent(s, e, 0) / runs, shifted += vlab::TorqueRmsPercent(s, e, 0.014) / runs;
    smoothed += vlab::TorqueRmsPercent(s, es, 0) / runs;
  }
  std::printf("ω = 2π: delay %.1f ms raw, %.1f ms smoothed (2 frames); RMS %% of weight: raw %.2f, shifted 14 ms "
              "%.2f, smoothed %.2f\n", 1e3 * raw_delay, 1e3 * delay, raw, shifted, smoothed);
  EXPECT_GT(raw_delay, 0.010);
  EXPECT_LT(std::abs(delay), 0.003);
  EXPECT_LT(smoothed, 0.5 * raw);
  EXPECT_LT(smoothed, 1.1 * shifted);
  // With the full F (the pipeline's linearization) the smoothed torque beats the paper's
  // recommended filter shifted; with the exponential Φ (the smoother given Φ itself) it is the
  // series Φ's to a few per cent.
  EkfDOptions full = o;
  full.linearization = EkfDLinearization::kFull;
  EkfDOptions expo = full;
  expo.transition = EkfDTransition::kExponential;
  double full_smoothed = 0, expo_smoothed = 0;
  for (int r = 0; r < runs; ++r) {
    const auto s = vlab::MakePendulumSensors(p, 100, 4, true, {}, 1 + r);
    full_smoothed += vlab::TorqueRmsPercent(s, vlab::RunPendulumEkfD(s, full, 2), 0) / runs;
    expo_smoothed += vlab::TorqueRmsPercent(s, vlab::RunPendulumEkfD(s, expo, 2), 0) / runs;
  }
  const double full_delay = vlab::TorqueDelay(exact, vlab::RunPendulumEkfD(exact, full, 2));
  std::printf("full F: smoothed %.2f (delay %.1f ms), exponential Φ %.2f\n", full_smoothed, 1e3 * full_delay,
              expo_smoothed);
  EXPECT_LT(full_smoothed, shifted);
  EXPECT_LT(std::abs(full_delay), 0.001);
  EXPECT_NEAR(expo_smoothed, full_smoothed, 0.1 * full_smoothed);
}

}  // namespace
}  // namespace myolive::biomech
