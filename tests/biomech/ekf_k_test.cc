#include "server/biomech/ekf_k.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "server/biomech/observability.h"
#include "tests/alloc_counter.h"
#include "tests/biomech/test_util.h"

namespace myolive::biomech {
namespace {

// The Woodbury correction against the textbook form K = P Hᵀ (H P Hᵀ + R)⁻¹ on the full state,
// with the weak priors written as explicit pseudo-measurement rows.
TEST(EkfK, CorrectionEqualsTheTextbookUpdate) {
  const Model& m = testing::DefaultModel();
  EkfKOptions o;
  EkfK ekf(m, o);
  KinematicsWorkspace kin(m);
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  const Eigen::VectorXd z0 = GenericPose(m);
  ekf.Initialize(z0);
  for (int i = 0; i < 3; ++i) ekf.Predict(0.01);
  CalcObservation(m, ekf.z(), &kin);
  Eigen::VectorXd y = kin.m;
  for (int i = 0; i < y.size(); ++i) y[i] += 0.01 * n(rng);
  for (int i : {3, 7, 20}) y.segment<3>(3 * i).setConstant(NAN);  // lost markers
  const Eigen::VectorXd x0 = ekf.x();
  const Eigen::MatrixXd P0 = ekf.P();
  ASSERT_EQ(ekf.Correct(m, kin, y), CorrectStatus::kUpdated);

  // Dense: rows for the visible markers, one per prior on a coordinate, one per axial pair.
  const int nz = m.num_dofs, N = 3 * nz;
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> r, nu;
  for (int i = 0; i < m.num_markers(); ++i) {
    if (!y.segment<3>(3 * i).allFinite()) continue;
    for (int c = 0; c < 3; ++c) {
      Eigen::VectorXd h = Eigen::VectorXd::Zero(N);
      h.head(nz) = kin.H.row(3 * i + c).transpose();
      rows.push_back(h), r.push_back(o.sigma_m2), nu.push_back(y[3 * i + c] - kin.m[3 * i + c]);
    }
  }
  for (const Body& b : m.bodies) {
    for (int k = 0; k < b.num_dofs; ++k) {
      const int j = b.first_dof + k;
      if (b.joint == JointType::kFree && k < 3) continue;
      Eigen::VectorXd h = Eigen::VectorXd::Zero(N);
      h[j] = 1;
      rows.push_back(h);
      r.push_back(HasAbsoluteOrientation(b.joint) ? o.prior_sigma2 : o.prior_sigma2_relative);
      nu.push_back(-x0[j]);
    }
    if (b.joint == JointType::kSpherical && b.parent >= 0 &&
        HasAbsoluteOrientation(m.bodies[b.parent].joint)) {
      const Body& P = m.bodies[b.parent];
      const int c = b.first_dof + 2, p = P.first_dof + (P.joint == JointType::kFree ? 5 : 2);
      Eigen::VectorXd h = Eigen::VectorXd::Zero(N);
      h[c] = 1, h[p] = -1;
      rows.push_back(h), r.push_back(o.prior_sigma2_axial), nu.push_back(-(x0[c] - x0[p]));
    }
  }
  Eigen::MatrixXd H(rows.size(), N);
  for (size_t i = 0; i < rows.size(); ++i) H.row(i) = rows[i].transpose();
  const Eigen::VectorXd R = Eigen::Map<Eigen::VectorXd>(r.data(), r.size());
  const Eigen::VectorXd v = Eigen::Map<Eigen::VectorXd>(nu.data(), nu.size());
  Eigen::MatrixXd S = H * P0 * H.transpose();
  S.diagonal() += R;
  const Eigen::MatrixXd K = P0 * H.transpose() * S.inverse();
  const Eigen::VectorXd x1 = x0 + K * v;
  const Eigen::MatrixXd P1 = P0 - K * H * P0;
  EXPECT_LT((ekf.x() - x1).norm() / (x1 - x0).norm(), 1e-8);
  EXPECT_LT((ekf.P() - P1).norm() / P0.norm(), 1e-9);
  EXPECT_LT((ekf.P() - ekf.P().transpose()).norm(), 1e-14 * P0.norm());
}

TEST(EkfK, PredictionIsTheDiscreteWienerProcessAccelerationModel) {
  const Model& m = testing::DefaultModel();
  EkfKOptions o;
  o.sigma_w2 = 625;
  EkfK ekf(m, o);
  Eigen::VectorXd z0 = GenericPose(m);
  ekf.Initialize(z0);
  const Eigen::MatrixXd P0 = ekf.P();
  const double dt = 0.0123;
  ekf.Predict(dt);
  // Eq. (2)–(3) assembled densely.
  const int n = m.num_dofs;
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(3 * n, 3 * n);
  Phi.block(0, n, n, n).diagonal().setConstant(dt);
  Phi.block(0, 2 * n, n, n).diagonal().setConstant(0.5 * dt * dt);
  Phi.block(n, 2 * n, n, n).diagonal().setConstant(dt);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  const double g[3] = {0.5 * dt * dt, dt, 1};
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) Q(a * n + i, b * n + i) = o.sigma_w2 * g[a] * g[b];
  EXPECT_LT((ekf.P() - (Phi * P0 * Phi.transpose() + Q)).norm(), 1e-12 * P0.norm());
}

TEST(EkfK, StepsDoNotAllocate) {
  const Model& m = testing::DefaultModel();
  EkfK ekf(m, EkfKOptions());
  KinematicsWorkspace kin(m);
  ekf.Initialize(GenericPose(m));
  CalcObservation(m, ekf.z(), &kin);
  Eigen::VectorXd y = kin.m;
  y.segment<3>(0).setConstant(NAN);
  testing::CountAllocations count;
  ekf.Predict(0.01);
  CalcObservation(m, ekf.z(), &kin);
  ekf.Correct(m, kin, y);
  EXPECT_EQ(count.count(), 0u);
}

TEST(EkfK, NoMarkersLeavesTheStateAlone) {
  const Model& m = testing::DefaultModel();
  EkfK ekf(m, EkfKOptions());
  KinematicsWorkspace kin(m);
  ekf.Initialize(GenericPose(m));
  CalcObservation(m, ekf.z(), &kin);
  const Eigen::VectorXd x = ekf.x();
  EXPECT_EQ(ekf.Correct(m, kin, Eigen::VectorXd::Constant(3 * m.num_markers(), NAN)),
            CorrectStatus::kNoMarkers);
  EXPECT_EQ(ekf.x(), x);
}

}  // namespace
}  // namespace myolive::biomech
