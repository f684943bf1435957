// The muscle stage on a virtual-lab gait: paths and moment arms J (target < 10 µs; the paper:
// 34 µs) and the warm-started static optimization (target < 20 µs; the paper: < 150 µs), frame
// after frame through the take (the warm start sees the real frame-to-frame changes).
#include <benchmark/benchmark.h>

#include "drivers/virtual_lab/motions.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "server/biomech/muscle_analysis.h"
#include "server/models/model_loader.h"
#include "tests/bench/bench_util.h"

namespace {

using namespace myolive;

struct GaitFrames {
  biomech::Model model;
  std::vector<Eigen::MatrixXd> A;   // actuated moment arms per frame
  std::vector<Eigen::VectorXd> T;   // actuated efforts
  std::vector<Eigen::VectorXd> z;
  GaitFrames() {
    const biomech::Model ref = models::BuildModel(models::DefaultModelSpec());
    vlab::SynthOptions o;
    o.motion = "gait";
    o.duration = 8;
    o.seed = 1;
    const vlab::Take take = vlab::GenerateTake(ref, o);
    model = take.model;
    const auto motion = vlab::MakeMotion(vlab::MotionKind::kGait, model);
    biomech::KinematicsWorkspace kin(model);
    biomech::DynamicsWorkspace dyn(model);
    biomech::MuscleAnalysis mus(model);
    vlab::FrameTruth truth;
    // Walking only: the pass starts 1 s after the blend into the motion (standing frames would
    // make the warm start trivial).
    for (int i = 0; i < take.num_frames(); ++i) {
      if (take.time[i] < vlab::kBlendEnd + 1.0) continue;
      vlab::CalcFrameTruth(model, *motion, take.time[i], &kin, &dyn, &truth);
      biomech::SolveInverseDynamics(model, kin, truth.zd, truth.zdd, &dyn);
      mus.Run(model, kin, dyn);
      A.push_back(mus.actuated_arms());
      T.push_back(mus.actuated_efforts());
      z.push_back(truth.z);
    }
  }
};
const GaitFrames& Frames() {
  static const GaitFrames f;
  return f;
}

void BM_MusclePathsAndMomentArms(benchmark::State& state) {
  const GaitFrames& f = Frames();
  biomech::KinematicsWorkspace kin(f.model);
  biomech::MuscleWorkspace ws(f.model);
  size_t i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    biomech::CalcBodyPoses(f.model, f.z[i], &kin);
    state.ResumeTiming();
    biomech::CalcMusclePaths(f.model, kin, &ws);
    biomech::CalcMomentArms(f.model, kin, &ws);
    benchmark::DoNotOptimize(ws.J.data());
    i = (i + 1) % f.z.size();
  }
}
BENCHMARK(BM_MusclePathsAndMomentArms)->Apply(myolive::bench::Configure);

// Frame after frame through the take; warm: from the previous frame's solution.
void RunStaticOptimization(benchmark::State& state, bool warm) {
  const GaitFrames& f = Frames();
  Eigen::VectorXd f0(f.model.num_muscles());
  for (int m = 0; m < f0.size(); ++m) f0[m] = f.model.muscles[m].max_force;
  biomech::StaticOptimizer qp(f.model.num_muscles(), static_cast<int>(f.model.actuated_efforts.size()));
  size_t i = 0;
  double iterations = 0, n = 0;
  for (auto _ : state) {
    qp.Solve(f.A[i], f0, f.T[i], warm);
    iterations += qp.iterations(), ++n;
    i = (i + 1) % f.A.size();
  }
  state.counters["iterations"] = iterations / n;
}
void BM_StaticOptimizationWarm(benchmark::State& state) { RunStaticOptimization(state, true); }
void BM_StaticOptimizationCold(benchmark::State& state) { RunStaticOptimization(state, false); }
BENCHMARK(BM_StaticOptimizationWarm)->Apply(myolive::bench::Configure);
BENCHMARK(BM_StaticOptimizationCold)->Apply(myolive::bench::Configure);

}  // namespace
