// Inverse dynamics per frame for the full model (target ≤ 10 µs), against Simbody's on the
// same tree and state in the same run.
#include <benchmark/benchmark.h>

#include <Eigen/LU>
#include <random>

#include "server/biomech/body_parameters.h"
#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/equations_of_motion.h"
#include "server/biomech/force_plates.h"
#include "server/biomech/observability.h"
#include "server/models/model_loader.h"
#include "tests/bench/bench_util.h"
#include "tests/biomech/simbody_tree.h"

namespace {

using namespace myolive;

struct Fixture {
  biomech::Model model = models::BuildModel(models::DefaultModelSpec());
  Eigen::VectorXd z, zd, zdd;
  std::vector<biomech::PlateSample> plates{2};
  Fixture() {
    Eigen::VectorXd k = Eigen::VectorXd::Constant(model.num_scale_factors, 1.05);
    biomech::ApplyScaleFactors(k, &model);
    biomech::ScaleBodySegmentParameters(70, &model);
    std::mt19937 rng(1);
    std::normal_distribution<double> n(0, 1);
    z = biomech::GenericPose(model);
    zd = Eigen::VectorXd::NullaryExpr(model.num_dofs, [&] { return n(rng); });
    zdd = Eigen::VectorXd::NullaryExpr(model.num_dofs, [&] { return 10 * n(rng); });
    plates[0].f_W = {10, 5, 400};
    plates[1].f_W = {-8, 3, 300};
  }
};

// Poses, velocities, plate assignment and the recursive Newton–Euler solve: the per-frame cost.
void BM_InverseDynamics(benchmark::State& state) {
  Fixture f;
  biomech::KinematicsWorkspace kin(f.model);
  biomech::DynamicsWorkspace dyn(f.model);
  biomech::PlateAssignment a;
  for (auto _ : state) {
    biomech::CalcBodyPoses(f.model, f.z, &kin);
    biomech::CalcBodyVelocities(f.model, f.zd, &kin);
    biomech::AssignPlatesToFeet(f.model, kin, f.plates.data(), 2, 1.0, &a, &dyn.external);
    biomech::SolveInverseDynamics(f.model, kin, f.zd, f.zdd, &dyn);
    benchmark::DoNotOptimize(dyn.T.data());
  }
}
BENCHMARK(BM_InverseDynamics)->Apply(bench::Configure);

// The paper's explicit form: R, M = RᵀM̄R, Q0, B, then Bᵀ T = M z̈ − Q0 by LU (allocates).
void BM_InverseDynamicsExplicit(benchmark::State& state) {
  Fixture f;
  biomech::KinematicsWorkspace kin(f.model);
  biomech::DynamicsWorkspace dyn(f.model);
  biomech::EquationsOfMotion eom(f.model);
  for (auto _ : state) {
    biomech::CalcBodyPoses(f.model, f.z, &kin);
    biomech::CalcBodyVelocities(f.model, f.zd, &kin);
    biomech::CalcEquationsOfMotion(f.model, kin, f.zd, dyn.external, &eom);
    const Eigen::VectorXd T = eom.B.transpose().partialPivLu().solve(eom.M * f.zdd - eom.Q0);
    benchmark::DoNotOptimize(T.data());
  }
}
BENCHMARK(BM_InverseDynamicsExplicit)->Apply(bench::Configure);

// Our kinematics and accelerations at the fixture's state, and Simbody's tree of the model.
struct SimbodyFixture : Fixture {
  biomech::KinematicsWorkspace kin{model};
  biomech::DynamicsWorkspace dyn{model};
  testing::SimbodyTree simbody{model};
  SimbodyFixture() {
    biomech::CalcBodyPoses(model, z, &kin);
    biomech::CalcBodyVelocities(model, zd, &kin);
    biomech::CalcBodyAccelerations(model, kin, zd, zdd, &dyn);
  }
  Eigen::VectorXd Solve() { return simbody.InverseDynamics(kin, dyn, z, zd, zdd, dyn.external); }
};

// Simbody: setting its state from ours, realizing to velocity, and its O(n) inverse dynamics.
void BM_SimbodyInverseDynamics(benchmark::State& state) {
  SimbodyFixture f;
  for (auto _ : state) {
    const Eigen::VectorXd T = f.Solve();
    benchmark::DoNotOptimize(T.data());
  }
}
BENCHMARK(BM_SimbodyInverseDynamics)->Apply(bench::Configure);

// Simbody's calcResidualForceIgnoringConstraints alone, state already realized.
void BM_SimbodyResidualOnly(benchmark::State& state) {
  SimbodyFixture f;
  f.Solve();
  for (auto _ : state) f.simbody.ResidualOnly();
}
BENCHMARK(BM_SimbodyResidualOnly)->Apply(bench::Configure);

}  // namespace
