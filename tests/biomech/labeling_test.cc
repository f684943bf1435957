#include "server/biomech/labeling.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>
#include <random>

#include "server/biomech/scaling.h"
#include "tests/biomech/test_util.h"

namespace myolive::biomech {
namespace {

TEST(Assignment, MatchesBruteForce) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0, 10);
  Assignment a(6, 8);
  for (int trial = 0; trial < 200; ++trial) {
    const int r = 1 + trial % 6, c = r + trial % 3;
    Eigen::MatrixXd C = Eigen::MatrixXd::NullaryExpr(r, c, [&] { return u(rng); });
    std::vector<int> sol(r);
    const double cost = a.Solve(C, sol.data());
    // Brute force over column permutations.
    std::vector<int> cols(c);
    std::iota(cols.begin(), cols.end(), 0);
    double best = 1e300;
    do {
      double s = 0;
      for (int i = 0; i < r; ++i) s += C(i, cols[i]);
      best = std::min(best, s);
    } while (std::next_permutation(cols.begin(), cols.end()));
    ASSERT_NEAR(cost, best, 1e-9) << "trial " << trial;
    std::vector<int> used = sol;
    std::sort(used.begin(), used.end());
    ASSERT_EQ(std::unique(used.begin(), used.end()), used.end());
  }
}

// A subject near the reference pose, turned by any yaw, with ghosts and missing markers:
// every found marker gets its own point, and scaling recovers the true factors.
TEST(InitialLabeling, FindsEveryMarkerAtAnyHeadingWithGhosts) {
  const Model& ref = testing::DefaultModel();
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 12; ++trial) {
    Model subject = ref;
    Eigen::VectorXd k(ref.num_scale_factors);
    const double s = 1 + 0.1 * u(rng);
    for (int i = 0; i < k.size(); ++i) k[i] = s * (1 + 0.03 * n(rng));
    ApplyScaleFactors(k, &subject);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(ref.num_dofs);
    const double yaw = M_PI * u(rng);
    for (const Body& b : subject.bodies) {
      const int g = b.first_dof + (b.joint == JointType::kFree ? 5 : 2);
      if (HasAbsoluteOrientation(b.joint)) z[g] = yaw;
      for (int j = 0; j < b.num_dofs; ++j)
        if (!(b.joint == JointType::kFree && j < 3)) z[b.first_dof + j] += 0.08 * u(rng);
    }
    z.head<3>() << 2 * u(rng), 2 * u(rng), 1.05 * s;
    KinematicsWorkspace kin(subject);
    CalcBodyPoses(subject, z, &kin);
    CalcMarkerPositions(subject, &kin);
    // Points: markers (two missing) plus 5 ghosts, shuffled.
    std::vector<int> truth;
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i < subject.num_markers(); ++i)
      if (i != 5 && i != 17) pts.push_back(kin.m.segment<3>(3 * i) + Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.005), truth.push_back(i);
    for (int g = 0; g < 5; ++g)
      pts.push_back(Eigen::Vector3d(z[0] + u(rng), z[1] + u(rng), 1 + u(rng))), truth.push_back(-1);
    std::vector<int> order(pts.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    Eigen::Matrix3Xd P(3, pts.size());
    for (size_t c = 0; c < order.size(); ++c) P.col(c) = pts[order[c]];
    const InitialLabeling lab = LabelFromReferencePose(ref, P);
    ASSERT_TRUE(lab.ok) << "trial " << trial << " rms " << lab.rms;
    int right = 0;
    for (int i = 0; i < ref.num_markers(); ++i) {
      if (lab.point_of_marker[i] < 0) continue;
      ASSERT_EQ(truth[order[lab.point_of_marker[i]]], i) << "trial " << trial << " marker " << ref.markers[i].name;
      ++right;
    }
    EXPECT_GE(right, ref.num_markers() - 2 - 1);
    // Scaling from the labels.
    Eigen::VectorXd y = Eigen::VectorXd::Constant(3 * ref.num_markers(), NAN);
    for (int i = 0; i < ref.num_markers(); ++i)
      if (lab.point_of_marker[i] >= 0) y.segment<3>(3 * i) = P.col(lab.point_of_marker[i]);
    Eigen::VectorXd z0 = Eigen::VectorXd::Zero(ref.num_dofs);
    z0.head<3>() = lab.translation;
    for (const Body& b : ref.bodies)
      if (HasAbsoluteOrientation(b.joint)) z0[b.first_dof + (b.joint == JointType::kFree ? 5 : 2)] = lab.yaw;
    const ScalingResult sc = SolveScaling(ref, y, z0, Eigen::VectorXd::Constant(k.size(), lab.scale));
    ASSERT_TRUE(sc.ok()) << ToString(sc.status) << " rms " << sc.rms << " worst " << sc.worst_marker;
    EXPECT_LT(sc.rms, 0.008);
    // 17 factors from 34 markers with 5 mm noise: most within 3 %, the weakly observed ones
    // (a hand's, the trunk's width) within 20 %.
    Eigen::VectorXd e = (sc.k - k).cwiseAbs();
    std::sort(e.data(), e.data() + e.size());
    EXPECT_LT(e[e.size() / 2], 0.03) << "trial " << trial;
    EXPECT_LT(e[e.size() - 1], 0.2) << "trial " << trial;
  }
}

TEST(InitialLabeling, FailsCleanlyOnGarbage) {
  const Model& ref = testing::DefaultModel();
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-2, 2);
  const Eigen::Matrix3Xd P = Eigen::Matrix3Xd::NullaryExpr(3, 40, [&] { return u(rng); });
  EXPECT_FALSE(LabelFromReferencePose(ref, P).ok);
  EXPECT_FALSE(LabelFromReferencePose(ref, Eigen::Matrix3Xd(3, 0)).ok);
}

}  // namespace
}  // namespace myolive::biomech
