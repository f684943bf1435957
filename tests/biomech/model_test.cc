// The default model file against the 2023 paper's Tables 1–3.
#include "server/biomech/model.h"

#include <gtest/gtest.h>

#include "server/biomech/kinematics.h"
#include "tests/biomech/test_util.h"

namespace myolive::biomech {
namespace {

using testing::DefaultModel;

struct JointRow {
  const char* body;  // the child body whose origin is this joint
  double x, y, z;    // Table 1, unscaled, in the parent's frame
};
// Table 1 of the 2023 paper (lumbar joint: trunk origin in the pelvis frame).
constexpr JointRow kTable1[] = {
    {"trunk", 0, 0, 0},           {"neck", 0, 0, 0.2574},       {"head", 0, 0, 0.1604},
    {"arm_r", 0, -0.1575, 0.2574}, {"forearm_r", 0, 0, -0.2753}, {"hand_r", 0, 0, -0.2362},
    {"arm_l", 0, 0.1575, 0.2574},  {"forearm_l", 0, 0, -0.2753}, {"hand_l", 0, 0, -0.2362},
    {"thigh_r", 0, -0.0795, -0.24}, {"shank_r", 0, 0, -0.3875},  {"foot_r", 0, 0, -0.3615},
    {"toes_r", 0.1017, 0, -0.0511}, {"thigh_l", 0, 0.0795, -0.24}, {"shank_l", 0, 0, -0.3875},
    {"foot_l", 0, 0, -0.3615},     {"toes_l", 0.1017, 0, -0.0511}};

TEST(DefaultModel, HasTheSizesOfThePaper) {
  const Model& m = DefaultModel();
  EXPECT_EQ(m.num_bodies(), 18);
  EXPECT_EQ(m.num_dofs, 52);
  EXPECT_EQ(m.num_scale_factors, 17);
  EXPECT_EQ(m.num_markers(), 36);
  EXPECT_EQ(m.protocol, "default36");
  int spherical = 0;
  for (const Body& b : m.bodies) spherical += b.joint == JointType::kSpherical;
  EXPECT_EQ(spherical, 14);  // 42 absolute Euler angles
  EXPECT_EQ(m.body(m.FindBody("pelvis")).joint, JointType::kFree);
  EXPECT_EQ(m.body(m.FindBody("neck")).joint, JointType::kUniversal);
  EXPECT_EQ(m.body(m.FindBody("toes_r")).joint, JointType::kRevolute);
  EXPECT_EQ(m.body(m.FindBody("toes_l")).joint, JointType::kRevolute);
}

TEST(DefaultModel, CoordinateLayoutIsTheDocumentedOne) {  // notation.h
  const Model& m = DefaultModel();
  const std::pair<const char*, int> first[] = {
      {"pelvis_tx", 0},  {"trunk_alpha", 6},    {"neck_flexion", 9}, {"head_alpha", 11},
      {"arm_r_alpha", 14}, {"hand_r_gamma", 22}, {"arm_l_alpha", 23}, {"thigh_r_alpha", 32},
      {"toes_r_flexion", 41}, {"thigh_l_alpha", 42}, {"toes_l_flexion", 51}};
  for (const auto& [name, index] : first) EXPECT_EQ(m.FindDof(name).value, index) << name;
}

TEST(DefaultModel, JointLocationsAreTable1) {
  const Model& m = DefaultModel();
  for (const JointRow& row : kTable1) {
    const BodyIndex b = m.FindBody(row.body);
    ASSERT_GE(b.value, 0) << row.body;
    EXPECT_EQ(m.body(b).p_PJ_ref, Eigen::Vector3d(row.x, row.y, row.z)) << row.body;
  }
}

// In the reference pose (all angles zero) every joint is at the sum of the Table 1 offsets
// along its chain, pelvis origin (the lumbar joint) at the world origin.
TEST(DefaultModel, ReferencePosePutsEveryJointWhereTable1Says) {
  const Model& m = DefaultModel();
  KinematicsWorkspace ws(m);
  CalcBodyPoses(m, Eigen::VectorXd::Zero(m.num_dofs), &ws);
  auto row = [](const std::string& body) -> const JointRow* {
    for (const JointRow& r : kTable1)
      if (body == r.body) return &r;
    return nullptr;
  };
  for (int b = 1; b < m.num_bodies(); ++b) {
    Eigen::Vector3d expected = Eigen::Vector3d::Zero();
    for (int c = b; m.bodies[c].parent >= 0; c = m.bodies[c].parent) {
      const JointRow* r = row(m.bodies[c].name);
      ASSERT_NE(r, nullptr) << m.bodies[c].name;
      expected += Eigen::Vector3d(r->x, r->y, r->z);
    }
    EXPECT_LT((ws.p_WB[b] - expected).norm(), 1e-15) << m.bodies[b].name;
    EXPECT_TRUE(ws.R_WB[b].isIdentity(0)) << m.bodies[b].name;
  }
  // Spot values: right ankle and left toe base in the world.
  EXPECT_LT((ws.p_WB[m.FindBody("foot_r").value] - Eigen::Vector3d(0, -0.0795, -0.989)).norm(),
            1e-12);
  EXPECT_LT((ws.p_WB[m.FindBody("toes_l").value] - Eigen::Vector3d(0.1017, 0.0795, -1.0401)).norm(),
            1e-12);
}

TEST(DefaultModel, ScaleFactorsAreTable2) {
  // Table 2: independent factors (1-based) acting on x, y, z of each segment; {12, 13} is the
  // foot and toes' z factor ½(k12 + k13).
  struct Row {
    const char* body;
    std::vector<int> x, y, z;
  };
  const Row rows[] = {{"pelvis", {1}, {2}, {3}},       {"trunk", {1}, {4}, {3}},
                      {"neck", {5}, {5}, {5}},          {"head", {5}, {5}, {5}},
                      {"arm_r", {6}, {6}, {6}},         {"forearm_r", {7}, {7}, {7}},
                      {"hand_r", {7}, {7}, {7}},        {"arm_l", {8}, {8}, {8}},
                      {"forearm_l", {9}, {9}, {9}},     {"hand_l", {9}, {9}, {9}},
                      {"thigh_r", {10}, {10}, {10}},    {"shank_r", {11}, {11}, {11}},
                      {"foot_r", {12}, {13}, {12, 13}}, {"toes_r", {12}, {13}, {12, 13}},
                      {"thigh_l", {14}, {14}, {14}},    {"shank_l", {15}, {15}, {15}},
                      {"foot_l", {16}, {17}, {16, 17}}, {"toes_l", {16}, {17}, {16, 17}}};
  const Model& m = DefaultModel();
  for (const Row& r : rows) {
    const Body& b = m.body(m.FindBody(r.body));
    const std::vector<int>* axes[3] = {&r.x, &r.y, &r.z};
    for (int a = 0; a < 3; ++a) {
      ASSERT_EQ(b.scale[a].count, static_cast<int>(axes[a]->size())) << r.body << " axis " << a;
      for (int i = 0; i < b.scale[a].count; ++i)
        EXPECT_EQ(b.scale[a].factor[i] + 1, (*axes[a])[i]) << r.body << " axis " << a;
    }
  }
  // The foot's z factor is the mean: k12 = 1.1, k13 = 0.9 gives 1.0.
  Eigen::VectorXd k = Eigen::VectorXd::Ones(17);
  k[11] = 1.1;
  k[12] = 0.9;
  EXPECT_DOUBLE_EQ(BodyScale(m.body(m.FindBody("foot_r")), k).z(), 1.0);
}

TEST(DefaultModel, BodySegmentParametersAreTable3WithTheErratum) {
  struct Row {
    const char* body;
    double mass, x, y, z, ixx, iyy, izz;
  };
  // Table 3, left-leg rows as corrected in DESIGN.md.
  const Row rows[] = {
      {"pelvis", 10.1285, 0, 0, -0.1841, 0.138007, 0.071918, 0.135865},
      {"trunk", 17.7962, 0, 0, 0.0884, 0.150064, 0.214446, 0.123759},
      {"neck", 0.7568, 0, 0, 0.0542, 0.001509, 0.001211, 0.001211},
      {"head", 3.0250, 0.0453, 0, 0.0178, 0.013815, 0.012666, 0.011455},
      {"arm_r", 1.4208, 0.0047, 0.0075, -0.1241, 0.010349, 0.011026, 0.002112},
      {"forearm_r", 1.0, 0.0028, -0.0028, -0.0983, 0.004374, 0.004069, 0.000675},
      {"hand_r", 0.3488, 0, 0, -0.0879, 0.000942, 0.000930, 0.000427},
      {"arm_l", 1.4208, 0.0047, -0.0075, -0.1241, 0.010349, 0.011026, 0.002112},
      {"forearm_l", 1.0, 0.0028, 0.0028, -0.0983, 0.004374, 0.004069, 0.000675},
      {"hand_l", 0.3488, 0, 0, -0.0879, 0.000942, 0.000930, 0.000427},
      {"thigh_r", 7.0208, -0.0161, -0.0125, -0.1661, 0.088659, 0.094880, 0.023717},
      {"shank_r", 2.5863, -0.0173, -0.0025, -0.1482, 0.026500, 0.026500, 0.003381},
      {"foot_r", 0.7796, 0.0409, -0.0043, -0.0306, 0.000517, 0.002316, 0.002176},
      {"toes_r", 0.0635, 0.0319, 0.0017, -0.0046, 0.000034, 0.000016, 0.000051},
      {"thigh_l", 7.0208, -0.0161, 0.0125, -0.1661, 0.088659, 0.094880, 0.023717},
      {"shank_l", 2.5863, -0.0173, 0.0025, -0.1482, 0.026500, 0.026500, 0.003381},
      {"foot_l", 0.7796, 0.0409, 0.0043, -0.0306, 0.000517, 0.002316, 0.002176},
      {"toes_l", 0.0635, 0.0319, -0.0017, -0.0046, 0.000034, 0.000016, 0.000051}};
  const Model& m = DefaultModel();
  double total = 0;
  for (const Row& r : rows) {
    const Body& b = m.body(m.FindBody(r.body));
    EXPECT_EQ(b.mass_ref, r.mass) << r.body;
    EXPECT_EQ(b.p_BG_ref, Eigen::Vector3d(r.x, r.y, r.z)) << r.body;
    EXPECT_EQ(b.I_BG_ref.diagonal(), Eigen::Vector3d(r.ixx, r.iyy, r.izz)) << r.body;
    EXPECT_TRUE(b.I_BG_ref.isDiagonal(0)) << r.body;
    total += b.mass_ref;
  }
  double model_total = 0;
  for (const Body& b : m.bodies) model_total += b.mass_ref;
  EXPECT_NEAR(model_total, 58.1461, 1e-10);
  EXPECT_NEAR(model_total, total, 1e-12);
}

// Each body with a spherical joint carries markers that, with its proximal joint centre, give
// at least three non-collinear points; the free pelvis has three non-collinear markers itself;
// each revolute toe has a marker off its axis.
TEST(DefaultModel, DefaultProtocolHasEnoughMarkersOnEveryBody) {
  const Model& m = DefaultModel();
  for (int b = 0; b < m.num_bodies(); ++b) {
    const Body& B = m.bodies[b];
    std::vector<Eigen::Vector3d> pts;
    if (B.joint != JointType::kFree) pts.push_back(Eigen::Vector3d::Zero());
    for (const Marker& mk : m.markers)
      if (mk.body == b) pts.push_back(mk.p_BM);
    auto non_collinear = [&] {
      for (size_t i = 0; i < pts.size(); ++i)
        for (size_t j = i + 1; j < pts.size(); ++j)
          for (size_t k = j + 1; k < pts.size(); ++k)
            if ((pts[j] - pts[i]).cross(pts[k] - pts[i]).norm() > 1e-4) return true;
      return false;
    };
    switch (B.joint) {
      case JointType::kFree:
      case JointType::kSpherical:
        EXPECT_TRUE(non_collinear()) << B.name;
        break;
      case JointType::kRevolute: {
        bool off_axis = false;
        for (size_t i = 1; i < pts.size(); ++i) off_axis |= pts[i].cross(B.axis[0]).norm() > 0.01;
        EXPECT_TRUE(off_axis) << B.name;
        break;
      }
      case JointType::kUniversal:
        break;  // the neck is observed through the head's markers (see Observability tests)
    }
  }
}

}  // namespace
}  // namespace myolive::biomech
