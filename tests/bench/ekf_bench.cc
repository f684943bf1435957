// One EKF-K step for 36 markers (156 states, 108 measurements): prediction, observation,
// on-the-fly labeling and correction. Target: labeling + predict + correct < 100 µs.
#include <benchmark/benchmark.h>

#include <random>

#include "server/biomech/ekf_k.h"
#include "server/biomech/labeling.h"
#include "server/biomech/observability.h"
#include "server/biomech/scaling.h"
#include "server/models/model_loader.h"
#include "tests/bench/bench_util.h"

namespace {

using namespace myolive;

struct Setup {
  biomech::Model model = models::BuildModel(models::DefaultModelSpec());
  biomech::KinematicsWorkspace kin{model};
  biomech::EkfK ekf{model, biomech::EkfKOptions()};
  Eigen::VectorXd y;
  Eigen::Matrix3Xd points;
  Setup() {
    const Eigen::VectorXd z = biomech::GenericPose(model);
    ekf.Initialize(z);
    biomech::CalcObservation(model, z, &kin);
    std::mt19937 rng(1);
    std::normal_distribution<double> n(0, 0.005);
    y = kin.m;
    for (int i = 0; i < y.size(); ++i) y[i] += n(rng);
    points = Eigen::Map<Eigen::Matrix3Xd>(y.data(), 3, model.num_markers());
    for (int i = 0; i < 20; ++i) {  // reach a steady-state covariance
      ekf.Predict(0.01);
      biomech::CalcObservation(model, ekf.z(), &kin);
      ekf.Correct(model, kin, y);
    }
  }
};

void BM_EkfPredict(benchmark::State& state) {
  Setup s;
  for (auto _ : state) {
    s.ekf.Predict(0.01);
    benchmark::DoNotOptimize(s.ekf.P().data());
  }
}
BENCHMARK(BM_EkfPredict)->Apply(bench::Configure);

void BM_EkfCorrect(benchmark::State& state) {
  Setup s;
  for (auto _ : state) {
    s.ekf.Correct(s.model, s.kin, s.y);
    benchmark::DoNotOptimize(s.ekf.P().data());
  }
  state.counters["MFLOP"] = 2e-6 * s.ekf.CorrectionMultiplyAdds(s.model.num_markers());
}
BENCHMARK(BM_EkfCorrect)->Apply(bench::Configure);

// One predict + correct at the steady state (a correction alone, repeated, shrinks P without
// bound and measures arithmetic on ever smaller, eventually subnormal numbers).
void BM_EkfPredictCorrect(benchmark::State& state) {
  Setup s;
  for (auto _ : state) {
    s.ekf.Predict(0.01);
    s.ekf.Correct(s.model, s.kin, s.y);
    benchmark::DoNotOptimize(s.ekf.P().data());
  }
}
BENCHMARK(BM_EkfPredictCorrect)->Apply(bench::Configure);

void BM_OnlineLabeling(benchmark::State& state) {
  Setup s;
  biomech::OnlineLabeler labeler(s.model, biomech::OnlineLabelingOptions());
  std::vector<int> mop(s.points.cols());
  Eigen::VectorXd y(s.y.size());
  const int n = s.model.num_dofs;
  const Eigen::MatrixXd P = s.ekf.P().topLeftCorner(n, n);
  const Eigen::MatrixXd dP = 0.1 * P;
  for (auto _ : state) {
    labeler.Label(s.model, s.kin, P, dP, s.points, &y, mop.data());
    benchmark::DoNotOptimize(y.data());
  }
}
BENCHMARK(BM_OnlineLabeling)->Apply(bench::Configure);

// The whole per-frame filter step as the tracker runs it.
void BM_TrackingStep(benchmark::State& state) {
  Setup s;
  biomech::OnlineLabeler labeler(s.model, biomech::OnlineLabelingOptions());
  std::vector<int> mop(s.points.cols());
  Eigen::VectorXd y(s.y.size());
  const int n = s.model.num_dofs;
  Eigen::MatrixXd P_post = s.ekf.P().topLeftCorner(n, n), dP(n, n);
  for (auto _ : state) {
    s.ekf.Predict(0.01);
    biomech::CalcObservation(s.model, s.ekf.z(), &s.kin);
    dP = s.ekf.P().topLeftCorner(n, n) - P_post;
    labeler.Label(s.model, s.kin, s.ekf.P().topLeftCorner(n, n), dP, s.points, &y, mop.data());
    s.ekf.Correct(s.model, s.kin, y);
    P_post = s.ekf.P().topLeftCorner(n, n);
    benchmark::DoNotOptimize(s.ekf.x().data());
  }
}
BENCHMARK(BM_TrackingStep)->Apply(bench::Configure);

}  // namespace

namespace {

// Initial labeling + scaling on an unlabeled cloud near the reference pose (target < 1 ms).
struct InitSetup {
  biomech::Model model = models::BuildModel(models::DefaultModelSpec());
  Eigen::Matrix3Xd points;
  Eigen::VectorXd y;
  InitSetup() {
    biomech::Model subject = model;
    biomech::ApplyScaleFactors(Eigen::VectorXd::Constant(model.num_scale_factors, 1.06), &subject);
    biomech::KinematicsWorkspace kin(subject);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(model.num_dofs);
    z.head<3>() << 0.3, -0.2, 1.1;
    biomech::CalcBodyPoses(subject, z, &kin);
    biomech::CalcMarkerPositions(subject, &kin);
    y = kin.m;
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0, 0.005);
    for (int i = 0; i < y.size(); ++i) y[i] += n(rng);
    points = Eigen::Map<Eigen::Matrix3Xd>(y.data(), 3, model.num_markers());
  }
};

void BM_InitialLabeling(benchmark::State& state) {
  InitSetup s;
  for (auto _ : state) benchmark::DoNotOptimize(biomech::LabelFromReferencePose(s.model, s.points).ok);
}
BENCHMARK(BM_InitialLabeling)->Apply(bench::Configure);

void BM_Scaling(benchmark::State& state) {
  InitSetup s;
  const biomech::InitialLabeling lab = biomech::LabelFromReferencePose(s.model, s.points);
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(s.model.num_dofs);
  z0.head<3>() = lab.translation;
  int iterations = 0;
  for (auto _ : state) {
    const biomech::ScalingResult r = biomech::SolveScaling(
        s.model, s.y, z0, Eigen::VectorXd::Constant(s.model.num_scale_factors, lab.scale));
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.k.data());
  }
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_Scaling)->Apply(bench::Configure);

}  // namespace
