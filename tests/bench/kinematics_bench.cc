// h(z) plus ∂m/∂z for the default 36-marker protocol (target ≤ 3 µs per evaluation).
#include <benchmark/benchmark.h>

#include <random>

#include "server/biomech/kinematics.h"
#include "server/biomech/observability.h"
#include "server/models/model_loader.h"
#include "tests/bench/bench_util.h"

namespace {

using namespace myolive;

void BM_ObservationAndJacobian(benchmark::State& state) {
  const biomech::Model model = models::BuildModel(models::DefaultModelSpec());
  biomech::KinematicsWorkspace ws(model);
  const Eigen::VectorXd z = biomech::GenericPose(model);
  for (auto _ : state) {
    biomech::CalcObservation(model, z, &ws);
    benchmark::DoNotOptimize(ws.H.data());
    benchmark::ClobberMemory();
  }
  state.counters["markers"] = model.num_markers();
  state.counters["groups"] = static_cast<double>(ws.groups.size());
}
BENCHMARK(BM_ObservationAndJacobian)->Apply(bench::Configure);

void BM_ObservationOnly(benchmark::State& state) {
  const biomech::Model model = models::BuildModel(models::DefaultModelSpec());
  biomech::KinematicsWorkspace ws(model);
  const Eigen::VectorXd z = biomech::GenericPose(model);
  for (auto _ : state) {
    biomech::CalcBodyPoses(model, z, &ws);
    biomech::CalcMarkerPositions(model, &ws);
    benchmark::DoNotOptimize(ws.m.data());
  }
}
BENCHMARK(BM_ObservationOnly)->Apply(bench::Configure);

}  // namespace
