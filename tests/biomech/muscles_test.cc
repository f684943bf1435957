// Muscle paths and moment arms: splines against exact polynomials, J against central finite
// differences of the path lengths (in ẏ = B ż), and the left/right symmetry of the imported set.
#include "server/biomech/muscles.h"

#include <gtest/gtest.h>

#include <random>

#include "server/biomech/equations_of_motion.h"
#include "tests/alloc_counter.h"
#include "tests/biomech/test_util.h"

namespace myolive::biomech {
namespace {

using testing::DefaultModel;

TEST(CubicSpline, ReproducesACubicExactlyWithSimmSplineEndConditions) {
  // The end conditions match the third derivative of the cubic through four knots: any cubic is
  // reproduced exactly, between and beyond the inner knots (an analytic property).
  auto f = [](double x) { return 0.3 - 1.2 * x + 0.7 * x * x - 0.45 * x * x * x; };
  auto df = [](double x) { return -1.2 + 1.4 * x - 1.35 * x * x; };
  std::vector<double> x{-2.0, -1.3, -0.2, 0.1, 0.9, 1.7}, y;
  for (double v : x) y.push_back(f(v));
  const CubicSpline s = MakeCubicSpline(x, y);
  for (double t = -2.0; t <= 1.7; t += 0.01) {
    EXPECT_NEAR(s.Value(t), f(t), 1e-12) << t;
    EXPECT_NEAR(s.Derivative(t), df(t), 1e-11) << t;
  }
  // Beyond the knots: linear, with the end slopes.
  EXPECT_NEAR(s.Value(2.7), f(1.7) + df(1.7) * 1.0, 1e-12);
  EXPECT_NEAR(s.Value(-2.5), f(-2.0) - df(-2.0) * 0.5, 1e-12);
}

TEST(CubicSpline, ThreeKnotsGiveTheParabolaTwoALineOneAConstant) {
  const CubicSpline p = MakeCubicSpline({0.0, 1.0, 3.0}, {1.0, 2.0, 10.0});  // 1 + 0 x + x²
  for (double t = 0; t <= 3; t += 0.25) EXPECT_NEAR(p.Value(t), 1.0 + t * t, 1e-12);
  const CubicSpline l = MakeCubicSpline({0.0, 2.0}, {1.0, 5.0});
  EXPECT_NEAR(l.Value(0.5), 2.0, 1e-15);
  EXPECT_NEAR(l.Value(3.0), 7.0, 1e-15);
  EXPECT_EQ(MakeCubicSpline({0.4}, {0.0018}).Value(-9.0), 0.0018);
  EXPECT_THROW(MakeCubicSpline({0.0, 0.0}, {1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(MakeCubicSpline({0.0, 1.0}, {1.0}), std::invalid_argument);
}

TEST(CubicSpline, IsTwiceContinuouslyDifferentiableAtItsKnots) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> x{0}, y{u(rng)};
  for (int i = 1; i < 9; ++i) x.push_back(x.back() + 0.2 + std::abs(u(rng))), y.push_back(u(rng));
  const CubicSpline s = MakeCubicSpline(x, y);
  for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(s.Value(x[i]), y[i], 1e-12);
  for (size_t i = 1; i + 1 < x.size(); ++i) {
    const double h = x[i] - x[i - 1];
    // Left piece's derivative and second derivative at its right end.
    const double d1 = s.b[i - 1] + 2 * s.c[i - 1] * h + 3 * s.d[i - 1] * h * h;
    const double d2 = 2 * s.c[i - 1] + 6 * s.d[i - 1] * h;
    EXPECT_NEAR(d1, s.b[i], 1e-10);
    EXPECT_NEAR(d2, 2 * s.c[i], 1e-9);
  }
}

// Poses a person can take: pelvis anywhere upright-ish, every joint within ±0.7 rad of the
// reference plus a knee flexion over the whole conditional range of the quadriceps.
Eigen::VectorXd HumanPose(const Model& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.7, 0.7), knee(0.0, 2.0);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(m.num_dofs);
  for (int j = 0; j < m.num_dofs; ++j) z[j] = u(rng);
  z[2] += 1.0;
  for (const char* shank : {"shank_r_beta", "shank_l_beta"})
    z[m.FindDof(shank).value] = z[m.FindDof(std::string(shank).replace(0, 5, "thigh")).value] + knee(rng);
  return z;
}

// −∂L/∂z by central differences, rows of muscles whose active set does not change on the way.
bool LengthGradient(const Model& m, const Eigen::VectorXd& z, Eigen::MatrixXd* G) {
  KinematicsWorkspace kin(m);
  MuscleWorkspace ws(m);
  CalcBodyPoses(m, z, &kin);
  CalcMusclePaths(m, kin, &ws);
  const std::vector<uint8_t> active = ws.active;
  const double h = 1e-6;
  G->setZero(m.num_muscles(), m.num_dofs);
  for (int j = 0; j < m.num_dofs; ++j) {
    Eigen::VectorXd zp = z, zm = z;
    zp[j] += h, zm[j] -= h;
    CalcBodyPoses(m, zp, &kin);
    CalcMusclePaths(m, kin, &ws);
    if (ws.active != active) return false;
    const Eigen::VectorXd Lp = ws.length;
    CalcBodyPoses(m, zm, &kin);
    CalcMusclePaths(m, kin, &ws);
    if (ws.active != active) return false;
    G->col(j) = -(Lp - ws.length) / (2 * h);
  }
  return true;
}

void ExpectMomentArmsMatchDifferences(const Model& m, const Eigen::VectorXd& z, double* worst) {
  KinematicsWorkspace kin(m);
  MuscleWorkspace ws(m);
  CalcBodyPoses(m, z, &kin);
  CalcMusclePaths(m, kin, &ws);
  CalcMomentArms(m, kin, &ws);
  Eigen::MatrixXd B;
  CalcInputMatrix(m, kin, &B);
  Eigen::MatrixXd G;
  ASSERT_TRUE(LengthGradient(m, z, &G)) << "the differences crossed a conditional point's switch";
  const Eigen::MatrixXd JB = ws.J * B;  // −L̇ = J ẏ = J B ż
  for (int i = 0; i < m.num_muscles(); ++i) {
    const double err = (JB.row(i) - G.row(i)).norm() / G.row(i).norm();
    *worst = std::max(*worst, err);
    EXPECT_LT(err, 1e-6) << m.muscles[i].name;
  }
}

TEST(Muscles, MomentArmsMatchCentralDifferencesOfPathLengthsAt200SeededPoses) {
  const Model& m = DefaultModel();
  ASSERT_EQ(m.num_muscles(), 86);
  std::mt19937 rng(2392);
  double worst = 0;
  int tested = 0;
  while (tested < 200) {
    const Eigen::VectorXd z = HumanPose(m, rng);
    Eigen::MatrixXd G;
    if (!LengthGradient(m, z, &G)) continue;  // within 1e-6 of a switch: draw again
    ExpectMomentArmsMatchDifferences(m, z, &worst);
    ++tested;
  }
  std::cout << "worst relative error of J·B vs −∂L/∂z over 200 poses: " << worst << "\n";
}

TEST(Muscles, MomentArmsMatchOnBothSidesOfAConditionalPointsSwitch) {
  // vas_int_r's third point is in the path while the knee angle θ ∈ [−2.618, −1.42] rad.
  const Model& m = DefaultModel();
  int vas = -1;
  for (int i = 0; i < m.num_muscles(); ++i)
    if (m.muscles[i].name == "vas_int_r") vas = i;
  ASSERT_GE(vas, 0);
  const MusclePoint& P = m.muscle_points[m.muscles[vas].first_point + 2];
  ASSERT_TRUE(P.conditional);
  KinematicsWorkspace kin(m);
  MuscleWorkspace ws(m);
  int both[2] = {0, 0};
  for (double side : {-1.0, 1.0}) {
    Eigen::VectorXd z = Eigen::VectorXd::Zero(m.num_dofs);
    z[2] = 1.0;
    z[m.FindDof("shank_r_beta").value] = -(P.range_max + side * 1e-3);  // θ = −β in the sagittal plane
    CalcBodyPoses(m, z, &kin);
    CalcMusclePaths(m, kin, &ws);
    EXPECT_NEAR(ws.theta[P.joint_body], P.range_max + side * 1e-3, 1e-12);
    both[side > 0] = ws.active[m.muscles[vas].first_point + 2];
    double worst = 0;
    ExpectMomentArmsMatchDifferences(m, z, &worst);
  }
  EXPECT_EQ(both[0], 1);  // inside the range
  EXPECT_EQ(both[1], 0);  // beyond it
}

TEST(Muscles, FlexionAngleGradientMatchesDifferencesOfTheAngle) {
  const Model& m = DefaultModel();
  std::mt19937 rng(11);
  KinematicsWorkspace kin(m);
  const int knee = m.FindBody("shank_l").value;
  for (int t = 0; t < 50; ++t) {
    const Eigen::VectorXd z = HumanPose(m, rng);
    CalcBodyPoses(m, z, &kin);
    Eigen::Vector3d g;
    MuscleFlexionAngle(m, kin, knee, &g);
    Eigen::MatrixXd B;
    CalcInputMatrix(m, kin, &B);
    Eigen::RowVectorXd d(m.num_dofs);
    for (int j = 0; j < m.num_dofs; ++j) {
      Eigen::VectorXd zp = z, zm = z;
      zp[j] += 1e-6, zm[j] -= 1e-6;
      CalcBodyPoses(m, zp, &kin);
      const double tp = MuscleFlexionAngle(m, kin, knee);
      CalcBodyPoses(m, zm, &kin);
      d[j] = (tp - MuscleFlexionAngle(m, kin, knee)) / 2e-6;
    }
    const Eigen::RowVectorXd gB = g.transpose() * B.middleRows(m.bodies[knee].first_dof, 3);
    EXPECT_LT((gB - d).norm(), 1e-7 * (1 + d.norm()));
  }
}

TEST(Muscles, LeftAndRightAreMirrorImagesInMirroredPoses) {
  // Gait2392 and our skeleton are symmetric: a muscle and its mirror have equal lengths in a
  // pose and its mirror image (y → −y: α, γ change sign, β does not).
  const Model& m = DefaultModel();
  std::mt19937 rng(3);
  KinematicsWorkspace kin(m);
  MuscleWorkspace ws(m), wm(m);
  for (int t = 0; t < 20; ++t) {
    const Eigen::VectorXd z = HumanPose(m, rng);
    Eigen::VectorXd zm = z;
    zm[1] = -z[1];
    for (int j = 0; j < m.num_dofs; ++j) {
      std::string n = m.dof_names[j];
      const bool flips = n.ends_with("_alpha") || n.ends_with("_gamma");
      for (auto [a, b] : {std::pair{"_r_", "_l_"}, std::pair{"_l_", "_r_"}})
        if (const auto p = n.find(a); p != std::string::npos) { n.replace(p, 3, b); break; }
      const int k = m.FindDof(n).value;
      if (k >= 0 && j >= 3) zm[k] = flips ? -z[j] : z[j];
    }
    CalcBodyPoses(m, z, &kin);
    CalcMusclePaths(m, kin, &ws);
    CalcBodyPoses(m, zm, &kin);
    CalcMusclePaths(m, kin, &wm);
    for (int i = 0; i < m.num_muscles(); ++i) {
      std::string mirror = m.muscles[i].name;
      mirror.back() = mirror.back() == 'r' ? 'l' : 'r';
      int k = -1;
      for (int q = 0; q < m.num_muscles(); ++q)
        if (m.muscles[q].name == mirror) k = q;
      ASSERT_GE(k, 0) << mirror;
      EXPECT_NEAR(ws.length[i], wm.length[k], 1e-9) << m.muscles[i].name;
    }
  }
}

TEST(Muscles, PointsScaleWithTheirSegmentLikeMarkers) {
  // Scaling every factor by c scales a pose's whole geometry by c: lengths and moment arms by c
  // (moving points too: their splines scale with the body).
  Model m = DefaultModel();
  std::mt19937 rng(8);
  const Eigen::VectorXd z = HumanPose(m, rng);
  KinematicsWorkspace kin(m);
  MuscleWorkspace a(m), b(m);
  CalcBodyPoses(m, z, &kin);
  CalcMusclePaths(m, kin, &a);
  CalcMomentArms(m, kin, &a);
  ApplyScaleFactors(Eigen::VectorXd::Constant(m.num_scale_factors, 1.1), &m);
  Eigen::VectorXd zs = z;
  zs.head<3>() *= 1.1;  // the pelvis position with the rest of the geometry
  CalcBodyPoses(m, zs, &kin);
  CalcMusclePaths(m, kin, &b);
  CalcMomentArms(m, kin, &b);
  EXPECT_LT((b.length - 1.1 * a.length).lpNorm<Eigen::Infinity>(), 1e-12);
  for (int i = 0; i < m.num_muscles(); ++i)
    for (int k : {m.FindDof("thigh_r_beta").value, m.FindDof("shank_l_beta").value})
      EXPECT_NEAR(b.J(i, k), 1.1 * a.J(i, k), 1e-12) << m.muscles[i].name;
  // Per-axis factors act per axis on a point's local coordinates.
  Eigen::VectorXd k = Eigen::VectorXd::Ones(m.num_scale_factors);
  k[10] = 0.9;  // the right shank (factor 11)
  ApplyScaleFactors(k, &m);
  for (const MusclePoint& p : m.muscle_points) {
    if (m.bodies[p.body].name == "shank_r" && !p.moving) {
      EXPECT_NEAR((p.p_B - 0.9 * p.p_B_ref).norm(), 0.0, 1e-15);
    }
  }
}

TEST(Muscles, PathComputationDoesNotAllocate) {
  const Model& m = DefaultModel();
  KinematicsWorkspace kin(m);
  MuscleWorkspace ws(m);
  std::mt19937 rng(1);
  const Eigen::VectorXd z = HumanPose(m, rng);
  CalcBodyPoses(m, z, &kin);
  testing::CountAllocations count;
  CalcMusclePaths(m, kin, &ws);
  CalcMomentArms(m, kin, &ws);
  EXPECT_EQ(count.count(), 0u);
}

}  // namespace
}  // namespace myolive::biomech
