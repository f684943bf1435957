// h(z) plus ∂m/∂z for the default 36-marker protocol (target ≤ 3 µs per evaluation).
#include <benchmark/benchmark.h>

#include <random>

#include "server/biomech/clinical.h"
#include "server/biomech/inverse_dynamics.h"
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

// The clinical variables of one frame (angles, moments, powers; Plug-in Gait lower body) from
// poses, velocities and the inverse dynamics' joint wrenches already computed.
void BM_ClinicalFrame(benchmark::State& state) {
  const biomech::Model model = models::BuildModel(models::DefaultModelSpec(), "plug_in_gait_lower_body");
  const biomech::ClinicalModel clinical = biomech::MakeClinicalModel(model);
  biomech::KinematicsWorkspace kin(model);
  biomech::DynamicsWorkspace dyn(model);
  const Eigen::VectorXd z = biomech::GenericPose(model), zd = Eigen::VectorXd::Constant(model.num_dofs, 0.3);
  biomech::CalcBodyPoses(model, z, &kin);
  biomech::CalcBodyVelocities(model, zd, &kin);
  biomech::SolveInverseDynamics(model, kin, zd, zd, &dyn);
  Eigen::VectorXd out(biomech::kClinicalCount);
  for (auto _ : state) {
    biomech::CalcClinical(model, clinical, kin, &dyn, 70, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_ClinicalFrame)->Apply(bench::Configure);

}  // namespace
