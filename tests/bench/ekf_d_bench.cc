// EKF-D on the 2025 paper's double pendulum: one predict + correct (Table 3's options), and a
// whole 4 s take at 100 Hz (target ≥ 10,000× real time; the paper's Matlab: about 180×). The
// full body: one predict + correct on a virtual-lab jump, full and simplified F, on one and two
// threads (targets ≤ 0.5 and ≤ 0.2 ms per frame: 20× and 50× real time at 100 Hz).
#include <benchmark/benchmark.h>

#include "studies/pendulum_study.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "server/biomech/full_body_plant.h"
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

}  // namespace
}  // namespace myolive
