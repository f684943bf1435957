// Clinical angles, moments and powers (server/biomech/clinical.h) against independent answers:
// rotation matrices rebuilt from the Cardan angles, the Grood–Suntay joint coordinate system as a
// second formulation, known poses, a statics problem solved by hand, and the chord function's
// defining conditions.
#include "server/biomech/clinical.h"

#include <set>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/force_plates.h"
#include "server/biomech/joint_centres.h"
#include "server/biomech/kinematics.h"
#include "server/models/model_loader.h"

namespace myolive::biomech {
namespace {

constexpr double kDeg = M_PI / 180;

Eigen::Matrix3d Rx(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d Ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

TEST(Cardan, AnglesRebuildTheirRotation) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.4, 1.4);
  for (int i = 0; i < 1000; ++i) {
    const double a = 2 * u(rng), b = u(rng), c = 2 * u(rng);
    const Eigen::Vector3d yxz = CardanYXZ(Ry(a) * Rx(b) * Rz(c));
    EXPECT_LT((Ry(yxz[0]) * Rx(yxz[1]) * Rz(yxz[2]) - Ry(a) * Rx(b) * Rz(c)).norm(), 1e-12);
    EXPECT_NEAR(yxz[0], a, 1e-12);
    EXPECT_NEAR(yxz[1], b, 1e-12);
    EXPECT_NEAR(yxz[2], c, 1e-12);
    const Eigen::Vector3d yzx = CardanYZX(Ry(a) * Rz(b) * Rx(c));  // (a, b about x, c about z)
    EXPECT_NEAR(yzx[0], a, 1e-12);
    EXPECT_NEAR(yzx[1], c, 1e-12);
    EXPECT_NEAR(yzx[2], b, 1e-12);
  }
}

// Grood & Suntay: e1 the proximal Y, e3 the distal Z, e2 = e3 × e1 floating; flexion about e1
// from the proximal X to e2's perpendicular, ab/adduction the angle between e1 and e3, rotation
// about e3 from the floating axis to the distal X. Equal to YXZ Cardan (CLINICAL.md).
Eigen::Vector3d GroodSuntay(const Eigen::Matrix3d& prox, const Eigen::Matrix3d& dist) {
  const Eigen::Vector3d e1 = prox.col(1), e3 = dist.col(2);
  const Eigen::Vector3d f = e1.cross(e3).normalized();  // the rotated X: floating ⟂ to e1 and e3
  const double flexion = std::atan2(-f.dot(prox.col(2)), f.dot(prox.col(0)));
  const double adduction = std::asin(-e3.dot(e1));
  const double rotation = std::atan2(f.cross(dist.col(0)).dot(e3), f.dot(dist.col(0)));
  return {flexion, adduction, rotation};
}

TEST(Cardan, YxzEqualsTheJointCoordinateSystem) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Matrix3d prox = Rz(u(rng)) * Ry(u(rng)) * Rx(u(rng));
    const Eigen::Matrix3d dist = prox * Ry(u(rng)) * Rx(u(rng)) * Rz(u(rng));
    EXPECT_LT((CardanYXZ(prox.transpose() * dist) - GroodSuntay(prox, dist)).norm(), 1e-10);
  }
}

class ClinicalPose : public ::testing::Test {
 protected:
  ClinicalPose()
      : model_(models::BuildModel(models::DefaultModelSpec(), "plug_in_gait_lower_body")),
        clinical_(MakeClinicalModel(model_)), kin_(model_), z_(Eigen::VectorXd::Zero(model_.num_dofs)) {
    for (auto& R : clinical_.R_BA) R.setIdentity();  // body axes: the poses below are exact
  }
  double Dof(const std::string& n) const { return model_.FindDof(n).value; }
  // Angles set as absolute body angles (R_WB = Rz Ry Rx); the clinical values.
  Eigen::VectorXd Evaluate() {
    CalcBodyPoses(model_, z_, &kin_);
    Eigen::VectorXd out(kClinicalCount);
    CalcClinical(model_, clinical_, kin_, nullptr, 70, out);
    return out;
  }
  Model model_;
  ClinicalModel clinical_;
  KinematicsWorkspace kin_;
  Eigen::VectorXd z_;
};

TEST_F(ClinicalPose, PureKneeFlexionReadsThirtyDegrees) {
  // The shank turned 30° about y (its distal end backwards), the thigh still: knee flexion.
  for (const char* s : {"shank_r_beta", "shank_l_beta", "foot_r_beta", "foot_l_beta"}) z_[Dof(s)] = 30 * kDeg;
  const Eigen::VectorXd c = Evaluate();
  for (int side = 0; side < 2; ++side) {
    const int o = side * kClinicalPerSide;
    EXPECT_NEAR(c[o + kKneeAngles], 30, 1e-9);
    EXPECT_NEAR(c[o + kKneeAngles + 1], 0, 1e-9);
    EXPECT_NEAR(c[o + kKneeAngles + 2], 0, 1e-9);
    EXPECT_NEAR(c[o + kHipAngles], 0, 1e-9);
    EXPECT_NEAR(c[o + kAnkleAngles], 0, 1e-9);
  }
}

TEST_F(ClinicalPose, SignsAsPlugInGaitReadsThem) {
  // Right hip flexed 20° (thigh forward: negative about y), adducted 10° (distal end towards
  // +y, medial on the right); left hip abducted 10° (its distal end to +y, lateral); right foot
  // dorsiflexed 15° (toes up: negative about y); right leg turned 12° internally (+z).
  z_[Dof("thigh_r_beta")] = z_[Dof("shank_r_beta")] = z_[Dof("foot_r_beta")] = -20 * kDeg;
  z_[Dof("foot_r_beta")] = -20 * kDeg - 15 * kDeg;
  const Eigen::VectorXd flexed = Evaluate();
  EXPECT_NEAR(flexed[kHipAngles], 20, 1e-9);
  EXPECT_NEAR(flexed[kKneeAngles], 0, 1e-9);
  EXPECT_NEAR(flexed[kAnkleAngles], 15, 1e-9);
  z_.setZero();
  for (const char* b : {"thigh_r", "shank_r", "foot_r", "thigh_l", "shank_l", "foot_l"})
    z_[Dof(std::string(b) + "_alpha")] = 10 * kDeg;
  const Eigen::VectorXd add = Evaluate();
  EXPECT_NEAR(add[kHipAngles + 1], 10, 1e-9);                    // right: adduction
  EXPECT_NEAR(add[kClinicalPerSide + kHipAngles + 1], -10, 1e-9);  // left: abduction
  z_.setZero();
  for (const char* b : {"thigh_r", "shank_r", "foot_r"}) z_[Dof(std::string(b) + "_gamma")] = 12 * kDeg;
  const Eigen::VectorXd rot = Evaluate();
  EXPECT_NEAR(rot[kHipAngles + 2], 12, 1e-9);
  EXPECT_NEAR(rot[kFootProgressAngles + 2], 12, 1e-9);  // the foot turned in: internal
  // The pelvis tilted forward 8° (its top towards +x: positive about y), the right side up 5°
  // (negative about x) and turned 6° to the left (+z): anterior tilt, right obliquity up, the
  // right side forward.
  z_.setZero();
  z_[Dof("pelvis_beta")] = 8 * kDeg;
  const Eigen::VectorXd tilt = Evaluate();
  EXPECT_NEAR(tilt[kPelvisAngles], 8, 1e-9);
  EXPECT_NEAR(tilt[kClinicalPerSide + kPelvisAngles], 8, 1e-9);
  z_.setZero();
  z_[Dof("pelvis_alpha")] = -5 * kDeg;
  const Eigen::VectorXd obl = Evaluate();
  EXPECT_NEAR(obl[kPelvisAngles + 1], 5, 1e-9);
  EXPECT_NEAR(obl[kClinicalPerSide + kPelvisAngles + 1], -5, 1e-9);
}

TEST_F(ClinicalPose, AnkleMomentOfAStandingFootByHand) {
  // The right foot level, 700 N straight up 0.10 m ahead of the ankle and nothing else but
  // gravity: statics of foot + toes give the ankle's internal moment about y, by hand.
  z_[Dof("pelvis_tz")] = 1.0;
  CalcBodyPoses(model_, z_, &kin_);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model_.num_dofs);
  CalcBodyVelocities(model_, zero, &kin_);
  DynamicsWorkspace dyn(model_);
  const int foot = model_.FindBody("foot_r").value, toes = model_.FindBody("toes_r").value;
  const Eigen::Vector3d ankle = kin_.p_WB[foot], P = ankle + Eigen::Vector3d(0.10, 0, -0.07);
  const Eigen::Vector3d F(0, 0, 700);
  dyn.external[foot].f_W = F;
  dyn.external[foot].n_WG = (P - CenterOfGravity(model_, kin_, foot)).cross(F);
  SolveInverseDynamics(model_, kin_, zero, zero, &dyn);
  Eigen::VectorXd c(kClinicalCount);
  CalcClinical(model_, clinical_, kin_, &dyn, 70, c);
  // Σ moments about the ankle on foot + toes = 0: M + (P − A) × F + Σ (G_i − A) × m_i g = 0.
  Eigen::Vector3d M = -(P - ankle).cross(F);
  for (int b : {foot, toes}) M -= (CenterOfGravity(model_, kin_, b) - ankle).cross(model_.bodies[b].mass * model_.gravity);
  EXPECT_NEAR(c[kAnkleMoment], M.y() / 70, 1e-9);  // plantarflexor +
  EXPECT_GT(c[kAnkleMoment], 0.9);                   // ≈ 70 N·m / 70 kg, resisting dorsiflexion
  EXPECT_NEAR(c[kAnklePower], 0, 1e-12);             // at rest
}

// A random state (seeded) and its inverse dynamics, for the power checks.
struct RandomMotion {
  explicit RandomMotion(uint64_t seed)
      : model(models::BuildModel(models::DefaultModelSpec(), "plug_in_gait_lower_body")), kin(model), dyn(model),
        z(Eigen::VectorXd::Zero(model.num_dofs)), zd(z) {
    Eigen::VectorXd zdd = z;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    for (int j = 0; j < model.num_dofs; ++j) z[j] = u(rng), zd[j] = 4 * u(rng), zdd[j] = 20 * u(rng);
    CalcBodyPoses(model, z, &kin);
    CalcBodyVelocities(model, zd, &kin);
    SolveInverseDynamics(model, kin, zd, zdd, &dyn);
  }
  Model model;
  KinematicsWorkspace kin;
  DynamicsWorkspace dyn;
  Eigen::VectorXd z, zd;
};

TEST(Power, MomentTimesRelativeAngularVelocity) {
  RandomMotion r(3);
  const Model& model = r.model;
  const KinematicsWorkspace& kin = r.kin;
  const DynamicsWorkspace& dyn = r.dyn;
  Eigen::VectorXd c(kClinicalCount);
  CalcClinical(model, MakeClinicalModel(model), kin, &dyn, 60, c);
  // The knee's power from the efforts: a spherical joint's effort is the moment on the child in
  // the parent's axes, conjugate to the relative angular velocity in the parent's axes.
  const int thigh = model.FindBody("thigh_r").value, shank = model.FindBody("shank_r").value;
  const Eigen::Vector3d w_rel_P = kin.R_WB[thigh].transpose() * (kin.w_WB[shank] - kin.w_WB[thigh]);
  const double power = dyn.T.segment<3>(model.bodies[shank].first_dof).dot(w_rel_P) / 60;
  EXPECT_NEAR(c[kKneePower], power, 1e-9 * std::max(1.0, std::abs(power)));
}

// Projected on the joint coordinate system, a joint's moments give its power with the Cardan
// angles' rates (Desroches et al. 2010): ω_rel = ȧ e1 + ḃ e2 + ċ e3, so with Plug-in Gait's signs
// P = −Σ (d angle_i / dt) · moment_i for the hip and the knee, on both sides. The rates by central
// differences of the angles, the power from the bodies' angular velocities.
TEST(Power, JointCoordinateSystemProjectionsGiveThePowerWithTheAngleRates) {
  RandomMotion r(5);
  const Model& model = r.model;
  KinematicsWorkspace& kin = r.kin;
  const Eigen::VectorXd &z = r.z, &zd = r.zd;
  ClinicalModel clinical = MakeClinicalModel(model);
  clinical.moment_frame = MomentFrame::kJcs;
  Eigen::VectorXd c(kClinicalCount), plus(kClinicalCount), minus(kClinicalCount);
  CalcClinical(model, clinical, kin, &r.dyn, 60, c);
  const double h = 1e-6;
  CalcBodyPoses(model, z + h * zd, &kin);
  CalcClinical(model, clinical, kin, nullptr, 60, plus);
  CalcBodyPoses(model, z - h * zd, &kin);
  CalcClinical(model, clinical, kin, nullptr, 60, minus);
  const Eigen::VectorXd rate = (plus - minus) / (2 * h) * kDeg;  // rad/s
  for (int side = 0; side < 2; ++side)
    for (int joint = 0; joint < 2; ++joint) {  // hip, knee
      const int o = side * kClinicalPerSide, angle = o + kHipAngles + 3 * joint, moment = o + kHipMoment + 3 * joint;
      const double p = -(rate.segment<3>(angle).dot(c.segment<3>(moment)));
      EXPECT_NEAR(c[o + kHipPower + joint], p, 1e-6 * std::max(1.0, std::abs(p))) << side << " " << joint;
    }
}

TEST(JointCentres, ChordFunctionMeetsItsConditions) {
  const Eigen::Vector3d H(0.05, -0.08, 0.9), K(0.02, -0.14, 0.48), T(0.06, -0.16, 0.7);
  const auto J = ChordJointCentre(H, K, T, 0.058);
  ASSERT_TRUE(J);
  EXPECT_NEAR((*J - K).norm(), 0.058, 1e-12);
  EXPECT_NEAR((H - *J).dot(K - *J), 0, 1e-12);
  EXPECT_NEAR((*J - H).dot((T - H).cross(K - H).normalized()), 0, 1e-12);  // in the plane
  EXPECT_GT(J->y(), K.y());  // medial of the lateral knee marker (right leg: towards +y)
  EXPECT_FALSE(ChordJointCentre(H, K, T, 1.0));  // farther than the hip: no solution
}

TEST(JointCentres, DavisHipMirrorsAndSitsBelowBehindTheAsis) {
  const Eigen::Vector3d r = DavisHipCentre(0.92, 0.245, 0.0699, 0.007, true);
  const Eigen::Vector3d l = DavisHipCentre(0.92, 0.245, 0.0699, 0.007, false);
  EXPECT_DOUBLE_EQ(r.y(), -l.y());
  EXPECT_LT(r.x(), 0);
  EXPECT_LT(r.y(), 0);
  EXPECT_LT(r.z(), 0);
  // By hand: C = 0.0905, a = 0.0769: X = C cos θ sin β − a cos β, …
  const double C = 0.115 * 0.92 - 0.0153, a = 0.0699 + 0.007;
  EXPECT_NEAR(r.x(), C * std::cos(0.5) * std::sin(0.314) - a * std::cos(0.314), 1e-15);
  EXPECT_NEAR(r.z(), -C * std::cos(0.5) * std::cos(0.314) - a * std::sin(0.314), 1e-15);
  EXPECT_NEAR(r.y(), C * std::sin(0.5) - 0.245 / 2, 1e-15);
}

}  // namespace
}  // namespace myolive::biomech

namespace myolive::biomech {
namespace {

TEST(ClinicalVariables, NameEveryOutputInTheLibrarysOrderWithUnitsAndSigns) {
  const std::vector<ClinicalVariable> v = ClinicalVariables();
  ASSERT_EQ(static_cast<int>(v.size()), kClinicalCount);
  const ClinicalVariable& knee = v[kKneeAngles];
  EXPECT_EQ(knee.id, "RKneeAngles_X");
  EXPECT_EQ(knee.name, "Right knee flexion");
  EXPECT_EQ(knee.unit, "deg");
  EXPECT_EQ(knee.joint, "Right knee");
  EXPECT_EQ(knee.sign, "flexion +");
  const ClinicalVariable& kam = v[kClinicalPerSide + kKneeMoment + 1];
  EXPECT_EQ(kam.id, "LKneeMoment_Y");
  EXPECT_EQ(kam.name, "Left knee adduction moment (external)");
  EXPECT_EQ(kam.unit, "N*m/kg");
  EXPECT_EQ(kam.kind, "moment");
  EXPECT_EQ(v[kAnklePower].id, "RAnklePower_Z");
  EXPECT_EQ(v[kAnklePower].unit, "W/kg");
  EXPECT_EQ(v.back().id, "LAnklePower_Z");
  // Ids are unique; names too.
  std::set<std::string> ids, names;
  for (const auto& c : v) ids.insert(c.id), names.insert(c.name);
  EXPECT_EQ(ids.size(), v.size());
  EXPECT_EQ(names.size(), v.size());
}

}  // namespace
}  // namespace myolive::biomech
