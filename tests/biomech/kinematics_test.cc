#include "server/biomech/kinematics.h"

#include <gtest/gtest.h>

#include <cstdio>

#include <Eigen/Geometry>
#include <random>

#include "server/biomech/observability.h"
#include "tests/biomech/test_util.h"

namespace myolive::biomech {
namespace {

using testing::DefaultModel;
using testing::RandomPose;

Eigen::VectorXd Observe(const Model& model, const Eigen::VectorXd& z) {
  KinematicsWorkspace ws(model);
  CalcBodyPoses(model, z, &ws);
  CalcMarkerPositions(model, &ws);
  return ws.m;
}

// Central differences of h with respect to z.
Eigen::MatrixXd FiniteDifferenceH(const Model& model, const Eigen::VectorXd& z, double h = 1e-6) {
  Eigen::MatrixXd J(3 * model.num_markers(), model.num_dofs);
  for (int j = 0; j < model.num_dofs; ++j) {
    Eigen::VectorXd zp = z, zm = z;
    zp[j] += h;
    zm[j] -= h;
    J.col(j) = (Observe(model, zp) - Observe(model, zm)) / (2 * h);
  }
  return J;
}

double RelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

TEST(Kinematics, JacobianMatchesCentralDifferencesAt200RandomPoses) {
  const Model& model = DefaultModel();
  KinematicsWorkspace ws(model);
  std::mt19937 rng(20231006);
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd z = RandomPose(model, rng);
    CalcObservation(model, z, &ws);
    const Eigen::MatrixXd fd = FiniteDifferenceH(model, z);
    const double err = RelativeError(ws.H, fd);
    worst = std::max(worst, err);
    ASSERT_LT(err, 1e-6) << "pose " << trial;
    // Exact zeros outside the pattern: a marker depends only on its body's ancestors.
    for (int i = 0; i < model.num_markers(); ++i)
      for (int j = 0; j < model.num_dofs; ++j) {
        int a = model.markers[i].body;
        while (a >= 0 && a != model.dof_body[j]) a = model.bodies[a].parent;
        if (a < 0) {
          ASSERT_EQ((ws.H.block<3, 1>(3 * i, j).norm()), 0.0);
        }
      }
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", worst);
  RecordProperty("worst_relative_error", buf);
  std::printf("worst relative error: %s\n", buf);
}

// A point fixed in a body: its Jacobian against central differences of its position, at every
// body (the feet's soles, the hands, the head: absolute and relative orientations alike).
TEST(Kinematics, PointJacobianMatchesCentralDifferences) {
  const Model& model = DefaultModel();
  KinematicsWorkspace ws(model), wp(model);
  std::mt19937 rng(20261225);
  Eigen::MatrixXd J(3, model.num_dofs), fd(3, model.num_dofs);
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd z = RandomPose(model, rng);
    CalcBodyPoses(model, z, &ws);
    for (int b = 0; b < model.num_bodies(); ++b) {
      const Eigen::Vector3d p_B(0.03 * b - 0.2, 0.05, -0.04);
      const Eigen::Vector3d p = CalcPointJacobian(model, ws, b, p_B, J);
      ASSERT_LT((p - (ws.p_WB[b] + ws.R_WB[b] * p_B)).norm(), 1e-15);
      for (int j = 0; j < model.num_dofs; ++j) {
        Eigen::VectorXd zp = z, zm = z;
        zp[j] += 1e-6, zm[j] -= 1e-6;
        CalcBodyPoses(model, zp, &wp);
        const Eigen::Vector3d a = wp.p_WB[b] + wp.R_WB[b] * p_B;
        CalcBodyPoses(model, zm, &wp);
        fd.col(j) = (a - (wp.p_WB[b] + wp.R_WB[b] * p_B)) / 2e-6;
      }
      worst = std::max(worst, RelativeError(J, fd));
    }
  }
  EXPECT_LT(worst, 1e-6);
  std::printf("worst relative error: %.3e\n", worst);
}

// Near β = ±π/2 the sequence Rz Ry Rx is singular: the axes of α and γ become parallel, so the
// columns of ∂m/∂z for α and γ of that body become dependent. The Jacobian stays exact (it still
// matches finite differences); what degrades is the conditioning, which the test measures.
TEST(Kinematics, JacobianNearEulerSingularityIsExactButIllConditioned) {
  const Model& model = DefaultModel();
  KinematicsWorkspace ws(model);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> off(-0.05, 0.05), sign(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd z = RandomPose(model, rng);
    for (const Body& b : model.bodies) {
      if (!HasAbsoluteOrientation(b.joint)) continue;
      const int beta = b.first_dof + (b.joint == JointType::kFree ? 4 : 1);
      z[beta] = (sign(rng) < 0 ? -1 : 1) * (M_PI / 2) + off(rng);
    }
    CalcObservation(model, z, &ws);
    ASSERT_LT(RelativeError(ws.H, FiniteDifferenceH(model, z, 1e-7)), 1e-6) << "pose " << trial;
    for (const Body& b : model.bodies) {
      if (!HasAbsoluteOrientation(b.joint)) continue;
      const int a = b.first_dof + (b.joint == JointType::kFree ? 3 : 0);
      // e_α · e_γ = −sin β: within 0.05 rad of the singularity the two axes are parallel to
      // better than 1 − cos(0.05).
      EXPECT_GT(std::abs(ws.e_W.col(a).dot(ws.e_W.col(a + 2))), std::cos(0.05) - 1e-12);
    }
  }
}

TEST(Kinematics, ScaleJacobianMatchesCentralDifferences) {
  const Model& ref = DefaultModel();
  KinematicsWorkspace ws(ref);
  Model scaled = ref;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> kd(0.8, 1.2);
  Eigen::MatrixXd dm_dk(3 * ref.num_markers(), ref.num_scale_factors);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd z = RandomPose(ref, rng);
    Eigen::VectorXd k(ref.num_scale_factors);
    for (int i = 0; i < k.size(); ++i) k[i] = kd(rng);
    ApplyScaleFactors(k, &scaled);
    CalcObservation(scaled, z, &ws);
    CalcMarkerScaleJacobian(scaled, ws, dm_dk);
    Eigen::MatrixXd fd(dm_dk.rows(), dm_dk.cols());
    const double h = 1e-6;
    for (int f = 0; f < k.size(); ++f) {
      Eigen::VectorXd kp = k, km = k;
      kp[f] += h;
      km[f] -= h;
      Model mp = ref, mm = ref;
      ApplyScaleFactors(kp, &mp);
      ApplyScaleFactors(km, &mm);
      fd.col(f) = (Observe(mp, z) - Observe(mm, z)) / (2 * h);
    }
    ASSERT_LT(RelativeError(dm_dk, fd), 1e-6) << "pose " << trial;
  }
}

// A second, independent formulation of h(z): compose rigid transforms with Eigen's
// AngleAxis (intrinsic z–y–x for the absolute angles) instead of Eqs. (4)–(5).
TEST(Kinematics, ObservationMatchesComposedTransforms) {
  const Model& model = DefaultModel();
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd z = RandomPose(model, rng);
    std::vector<Eigen::Isometry3d> X_WB(model.num_bodies());
    for (int b = 0; b < model.num_bodies(); ++b) {
      const Body& B = model.bodies[b];
      const double* q = z.data() + B.first_dof;
      const Eigen::Isometry3d X_WP =
          B.parent < 0 ? Eigen::Isometry3d::Identity() : X_WB[B.parent];
      auto euler = [](const double* a) {
        return Eigen::Matrix3d(Eigen::AngleAxisd(a[2], Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(a[1], Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(a[0], Eigen::Vector3d::UnitX()));
      };
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      switch (B.joint) {
        case JointType::kFree:
          X.translation() = Eigen::Vector3d(q[0], q[1], q[2]);
          X.linear() = euler(q + 3);
          break;
        case JointType::kSpherical:
          X.translation() = X_WP * B.p_PJ;
          X.linear() = euler(q);
          break;
        case JointType::kUniversal:
          X = X_WP * Eigen::Translation3d(B.p_PJ) * Eigen::AngleAxisd(q[0], B.axis[0]) *
              Eigen::AngleAxisd(q[1], B.axis[1]);
          break;
        case JointType::kRevolute:
          X = X_WP * Eigen::Translation3d(B.p_PJ) * Eigen::AngleAxisd(q[0], B.axis[0]);
          break;
      }
      X_WB[b] = X;
    }
    const Eigen::VectorXd m = Observe(model, z);
    for (int i = 0; i < model.num_markers(); ++i)
      ASSERT_LT((m.segment<3>(3 * i) - X_WB[model.markers[i].body] * model.markers[i].p_BM).norm(),
                1e-12);
  }
}

TEST(Kinematics, BodyVelocitiesMatchTimeDerivativesOfPoses) {
  const Model& model = DefaultModel();
  KinematicsWorkspace ws(model), wp(model), wm(model);
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, 2.0);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd z = RandomPose(model, rng);
    Eigen::VectorXd zd(model.num_dofs);
    for (int j = 0; j < zd.size(); ++j) zd[j] = n(rng);
    CalcBodyPoses(model, z, &ws);
    CalcBodyVelocities(model, zd, &ws);
    CalcBodyPoses(model, z + h * zd, &wp);
    CalcBodyPoses(model, z - h * zd, &wm);
    for (int b = 0; b < model.num_bodies(); ++b) {
      const Eigen::Vector3d v_fd = (wp.p_WB[b] - wm.p_WB[b]) / (2 * h);
      EXPECT_LT((ws.v_WBo[b] - v_fd).norm(), 1e-6 * (1 + v_fd.norm())) << model.bodies[b].name;
      const Eigen::Matrix3d W = (wp.R_WB[b] - wm.R_WB[b]) / (2 * h) * ws.R_WB[b].transpose();
      const Eigen::Vector3d w_fd(W(2, 1), W(0, 2), W(1, 0));  // [ω]× = Ṙ Rᵀ
      EXPECT_LT((ws.w_WB[b] - w_fd).norm(), 1e-6 * (1 + w_fd.norm())) << model.bodies[b].name;
    }
  }
}

TEST(Kinematics, EulerZYXMatchesElementaryRotations) {
  const Eigen::Matrix3d R = EulerZYX(0.3, -0.7, 2.1);
  const Eigen::Matrix3d E = Eigen::Matrix3d(Eigen::AngleAxisd(2.1, Eigen::Vector3d::UnitZ()) *
                                            Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitY()) *
                                            Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  EXPECT_LT((R - E).norm(), 1e-15);
}

TEST(Observability, DefaultProtocolObservesEveryCoordinate) {
  EXPECT_TRUE(FindUnobservedDofs(DefaultModel()).empty());
}

TEST(Observability, PlugInGaitLowerBodyLeavesUpperBodyAndToesUnobserved) {
  const Model model = models::BuildModel(models::DefaultModelSpec(), "plug_in_gait_lower_body");
  std::vector<std::string> names;
  for (int j : FindUnobservedDofs(model)) names.push_back(model.dof_names[j]);
  for (const char* n : {"trunk_alpha", "head_gamma", "neck_flexion", "hand_r_beta",
                        "toes_r_flexion", "toes_l_flexion"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  for (const char* n : {"pelvis_tx", "pelvis_gamma", "thigh_r_alpha", "foot_l_gamma"})
    EXPECT_EQ(std::find(names.begin(), names.end(), n), names.end()) << n;
}

TEST(Observability, RemovingAHandMarkerLosesTheHandsAxialRotation) {
  Model model = DefaultModel();
  model.markers.erase(model.markers.begin() + model.FindMarker("RMH5").value);
  std::vector<int> u = FindUnobservedDofs(model);
  ASSERT_FALSE(u.empty());
  for (int j : u) EXPECT_EQ(model.bodies[model.dof_body[j]].name, "hand_r");
}

}  // namespace
}  // namespace myolive::biomech

#include "tests/alloc_counter.h"

namespace myolive::biomech {
namespace {

TEST(Kinematics, PerFramePathDoesNotAllocate) {
  const Model& model = testing::DefaultModel();
  KinematicsWorkspace ws(model);
  const Eigen::VectorXd z = GenericPose(model);
  const Eigen::VectorXd zd = Eigen::VectorXd::Constant(model.num_dofs, 0.1);
  Eigen::MatrixXd dm_dk(3 * model.num_markers(), model.num_scale_factors);
  testing::CountAllocations count;
  CalcObservation(model, z, &ws);
  CalcBodyVelocities(model, zd, &ws);
  CalcMarkerScaleJacobian(model, ws, dm_dk);
  EXPECT_EQ(count.count(), 0u);
}

TEST(Kinematics, AllocationCounterSeesAllocations) {  // the check above can fail
  testing::CountAllocations count;
  Eigen::VectorXd v(1000);
  v.setZero();
  EXPECT_GT(count.count(), 0u);
}

}  // namespace
}  // namespace myolive::biomech
