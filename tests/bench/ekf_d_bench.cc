// EKF-D on the 2025 paper's double pendulum: one predict + correct (Table 3's options), and a
// whole 4 s take at 100 Hz (target ≥ 10,000× real time; the paper's Matlab: about 180×). The
// full body: one predict + correct on a virtual-lab jump, full and simplified F, on one and two
// threads (targets ≤ 0.5 and ≤ 0.2 ms per frame: 20× and 50× real time at 100 Hz).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>

#include "studies/pendulum_study.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "server/biomech/fixed_lag_smoother.h"
#include "server/biomech/full_body_plant.h"
#include "server/pipeline/ekf_d_stage.h"
#include "server/pipeline/tracker.h"
#include "server/biomech/pendulum_plant.h"
#include "server/models/model_loader.h"
#include "tests/bench/bench_util.h"

namespace myolive {
namespace {

using biomech::EkfDIntegrator;
using biomech::EkfDLinearization;
using biomech::EkfDProcessNoise;
using biomech::EkfDTransition;

biomech::EkfDOptions Options(int code) {  // integrator, Φ, Q, F_k from the benchmark's argument
  biomech::EkfDOptions o = vlab::PaperEkfDOptions(100);
  o.integrator = static_cast<EkfDIntegrator>(code / 1000);
  o.transition = static_cast<EkfDTransition>(code / 100 % 10);
  o.process_noise = static_cast<EkfDProcessNoise>(code / 10 % 10);
  o.linearization = static_cast<EkfDLinearization>(code % 10);
  return o;
}

void BM_PendulumEkfDStep(benchmark::State& state) {
  const vlab::PendulumSensors s =
      vlab::MakePendulumSensors(vlab::PendulumParams(), 100, 4, true, vlab::PendulumNoise(), 1);
  const biomech::PendulumPlant plant;
  biomech::PendulumEkfD f(plant, Options(static_cast<int>(state.range(0))));
  const vlab::PendulumState s0 = vlab::PendulumAt(vlab::PendulumParams(), 0);
  Eigen::VectorXd p0 = Eigen::VectorXd::Constant(12, 1e-4);
  int k = 0;
  for (auto _ : state) {
    if (k % 400 == 0) f.Initialize(s0.z, s0.zd, s0.T, p0);
    const int i = k % 400 + 1;
    f.Predict();
    benchmark::DoNotOptimize(f.Correct(s.markers.col(i), s.plates.col(i)));
    ++k;
  }
}
// Digits: integrator (0 Euler, 1 Heun, 2 trapezoidal), Φ (0 first, 1 second order, 2 exp),
// Q (0 Eq. 19, 1 Van Loan), F (0 full, 1 simplified). 1101: the recommended row.
BENCHMARK(BM_PendulumEkfDStep)->Arg(1101)->Arg(1100)->Arg(1211)->Arg(1)->Arg(2101);

void BM_PendulumEkfDTake(benchmark::State& state) {
  const vlab::PendulumSensors s =
      vlab::MakePendulumSensors(vlab::PendulumParams(), 100, 4, true, vlab::PendulumNoise(), 1);
  const biomech::EkfDOptions o = Options(1101);
  for (auto _ : state) benchmark::DoNotOptimize(vlab::RunPendulumEkfD(s, o).tau1.back());
  state.counters["rt_ratio"] = benchmark::Counter(4.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PendulumEkfDTake)->Unit(benchmark::kMillisecond);

// Frame after frame through a 3-s virtual jump with the paper's noise, from the truth, the feet's
// reactions as the plates measure them (both feet on plates).
void BM_FullBodyEkfDFrame(benchmark::State& state) {
  vlab::SynthOptions so;
  so.motion = "jump", so.duration = 3, so.seed = 3;
  const vlab::Take take = vlab::GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  const biomech::Model& m = take.model;
  const biomech::FullBodyPlant plant(m, biomech::FullBodyPriors::Recommended());
  biomech::EkfDOptions o = biomech::FullBodyEkfDOptions(m, so.rate);
  if (state.range(0)) o.linearization = EkfDLinearization::kSimplified;
  o.threads = static_cast<int>(state.range(1));
  biomech::EkfD f(plant, o);
  const int nz = m.num_dofs, nj = nz - 6, nT = plant.num_efforts(), n = take.num_frames();
  std::vector<Eigen::VectorXd> r(n, Eigen::VectorXd(12)), y(n, Eigen::VectorXd::Zero(plant.num_marker_coordinates()));
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd z = take.z.row(k).transpose();
    for (int s = 0; s < 2; ++s) {
      const vlab::FootTruth& ft = take.feet[k][s];
      r[k].segment<3>(6 * s) = ft.force;
      r[k].segment<3>(6 * s + 3) =
          plant.ReactionMoment(z, s, ft.force, ft.cop.cross(ft.force) + Eigen::Vector3d(0, 0, ft.free_moment));
    }
    y[k].head(take.markers.xyz.cols()) = take.markers.xyz.row(k).transpose();
  }
  Eigen::VectorXd T0(nT), p0(2 * nz + nT);
  T0 << take.T.row(0).tail(nj).transpose(), r[0];
  p0 << Eigen::VectorXd::Constant(nz, 1e-6), Eigen::VectorXd::Constant(nz, 1e-4), Eigen::VectorXd::Constant(nT, 1e-6);
  int k = 0;
  for (auto _ : state) {
    if (k % (n - 1) == 0) f.Initialize(take.z.row(0).transpose(), take.zd.row(0).transpose(), T0, p0);
    const int i = k % (n - 1) + 1;
    f.Predict(y[i]);
    benchmark::DoNotOptimize(f.Correct(r[i]));
    ++k;
  }
}
// {0: full F, 1: simplified; threads}.
BENCHMARK(BM_FullBodyEkfDFrame)->Args({0, 1})->Args({0, 2})->Args({1, 1})->Args({1, 2})->Apply(bench::Configure);

// The pipeline's EKF-D stage (full F, one thread) frame after frame through 10 s of the virtual
// gait with the paper's noise and the plates only: most steps beside the plates, their feet
// GroundSupport's (contact from the EKF-K, the split and residual rows). The EKF-K's states,
// efforts and wrenches are computed beforehand by the tracker. Argument: the fixed-lag
// smoother's lag (0: the causal filter; 2: the live default, its frames smoothed).
void BM_EkfDStageGaitFrame(benchmark::State& state) {
  vlab::SynthOptions so;
  so.motion = "gait", so.duration = 10, so.seed = 1;
  const vlab::Take take = vlab::GenerateTake(models::BuildModel(models::DefaultModelSpec()), so);
  const biomech::Model& m = take.model;
  pipeline::TrackerOptions to;
  pipeline::Tracker tracker(m, to, &m);
  const int n = take.num_frames();
  std::vector<Eigen::VectorXd> z(n), zd(n), T(n), y(n);
  std::vector<std::vector<biomech::BodyWrench>> ext(n);
  std::vector<std::vector<biomech::PlateSample>> plates(n);
  Eigen::Matrix3Xd pts(3, take.markers.num_markers());
  for (int f = 0; f < n; ++f) {
    for (int c = 0; c < pts.cols(); ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
    plates[f] = vlab::PlateSamples(take.plates, f);
    tracker.Step(take.time[f], pts, true, plates[f]);
    z[f] = tracker.z(), zd[f] = tracker.zd(), T[f] = tracker.efforts(), ext[f] = tracker.foot_wrenches();
    y[f] = take.markers.xyz.row(f).transpose();
  }
  pipeline::EkfDStage stage(m, so.rate, 0.2, 1, static_cast<int>(state.range(0)));
  int dynamic = 0, estimated = 0, frames = 0, smoothed = 0;
  std::vector<double> us;  // the EKF-D's frames
  us.reserve(4 * n);
  for (auto _ : state) {  // one iteration: the whole take
    stage.Reset();
    for (int f = 0; f < n; ++f) {
      const auto t0 = std::chrono::steady_clock::now();
      const bool d = stage.Step(take.time[f], z[f], zd[f], T[f], ext[f], y[f], plates[f]);
      if (d) us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      dynamic += d, estimated += d && (stage.estimated(0) || stage.estimated(1)), ++frames;
      smoothed += d && stage.smoothed();
    }
    if (us.size() > 3u * n) us.resize(3u * n);
  }
  std::sort(us.begin(), us.end());
  state.counters["ekf_d_share"] = static_cast<double>(dynamic) / frames;
  state.counters["estimated_share"] = static_cast<double>(estimated) / frames;
  state.counters["starts"] = stage.starts();
  state.counters["smoothed_share"] = static_cast<double>(smoothed) / frames;
  if (!us.empty()) state.counters["frame_median_us"] = us[us.size() / 2], state.counters["frame_p99_us"] = us[us.size() * 99 / 100];
}
BENCHMARK(BM_EkfDStageGaitFrame)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(5);

// The fixed-lag smoother's cost per frame on the full body's 162 states (lag 2): storing the
// prediction (its covariance factored) and the correction, and the backward pass.
void BM_FixedLagSmootherFullBody(benchmark::State& state) {
  const int n = 162;
  biomech::EkfDOptions o;
  o.dt = 0.01;
  biomech::FixedLagSmoother smoother(n, 2, o);
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < A.size(); ++i) A.data()[i] = normal(rng);
  const Eigen::MatrixXd P = A * A.transpose() / n + Eigen::MatrixXd::Identity(n, n), F = 0.1 * A;
  const Eigen::VectorXd x = Eigen::VectorXd::Ones(n);
  smoother.Corrected(x, P);
  for (auto _ : state) {
    smoother.Predicted(x, P, F);
    benchmark::DoNotOptimize(smoother.Corrected(x, P));
  }
}
BENCHMARK(BM_FixedLagSmootherFullBody)->Apply(bench::Configure);

}  // namespace
}  // namespace myolive
