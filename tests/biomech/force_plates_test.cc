// Plate geometry, centre of pressure and the paper's plate-to-foot assignment on a synthetic
// gait where the truth says which foot is on which plate.
#include "server/biomech/force_plates.h"

#include <gtest/gtest.h>

#include "drivers/virtual_lab/virtual_lab.h"
#include "tests/biomech/test_util.h"

namespace myolive::biomech {
namespace {

using Eigen::Vector3d;

TEST(ForcePlates, CenterOfPressureOfAKnownLoad) {
  const Model& m = testing::DefaultModel();
  const ForcePlate& p = m.force_plates[0];
  const PlateFrame f = CalcPlateFrame(p);
  EXPECT_TRUE(f.R_WP.isIdentity(1e-15));
  // 600 N down on the subject's foot at (0.1, −0.3) on the surface, with a 2 N·m free moment.
  const Vector3d F(15, -8, 600), cop(0.1, -0.3, 0);
  PlateSample s;
  s.f_W = F;
  s.n_WO = (cop - p.origin).cross(F) + Vector3d(0, 0, 2);
  const PlateReading r = CalcPlateReading(p, s);
  EXPECT_TRUE(r.loaded);
  EXPECT_LT((r.cop_W - cop).norm(), 1e-12);
  EXPECT_NEAR(r.free_moment, 2, 1e-12);
  // Below the 1 N threshold: the geometric centre.
  s.f_W = Vector3d(0.1, 0.2, 0.8);
  EXPECT_LT((CalcPlateReading(p, s).cop_W - f.center_W).norm(), 1e-15);
  EXPECT_FALSE(CalcPlateReading(p, s).loaded);
}

TEST(ForcePlates, AssignmentIsRightInEveryFrameOfASyntheticGait) {
  vlab::SynthOptions o;
  o.motion = "gait";
  o.duration = 30;
  o.seed = 5;
  const vlab::Take take = vlab::GenerateTake(testing::DefaultModel(), o);
  const Model& m = take.model;
  KinematicsWorkspace kin(m);
  std::vector<BodyWrench> external(m.num_bodies());
  PlateAssignment a;
  int loaded_frames = 0, airborne_near = 0, single_support = 0;
  for (int f = 0; f < take.num_frames(); ++f) {
    CalcBodyPoses(m, take.z.row(f).transpose(), &kin);
    const std::vector<PlateSample> s = vlab::PlateSamples(take.plates, f);  // noisy
    AssignPlatesToFeet(m, kin, s.data(), static_cast<int>(s.size()), 1.0, &a, &external);
    for (int foot = 0; foot < 2; ++foot) {
      const int plate = take.feet[f][foot].plate;
      if (plate < 0 || take.feet[f][foot].force.z() < 20) continue;
      ++loaded_frames;
      ASSERT_EQ(a.foot[plate], foot) << "frame " << f << " t = " << take.time[f];
      // The paper's warning: the other plate is unloaded and the airborne foot is farther from
      // its centre than the standing foot; assigning the least loaded plate first would fail.
      const int other = 1 - plate;
      const int swing = 1 - foot;
      if (take.feet[f][swing].force.z() == 0) {
        ++single_support;
        const double d_stand = (CenterOfGravity(m, kin, m.feet[foot]) - a.reading[other].cop_W).norm();
        const double d_swing = (CenterOfGravity(m, kin, m.feet[swing]) - a.reading[other].cop_W).norm();
        airborne_near += d_stand < d_swing;
      }
    }
  }
  EXPECT_GT(loaded_frames, 200);
  EXPECT_GT(single_support, 50);
  RecordProperty("airborne_foot_cases", airborne_near);
  std::printf("%d loaded-plate frames, %d in single support, %d where the standing foot is nearer the unloaded plate\n", loaded_frames, single_support, airborne_near);
}

TEST(ForcePlates, AssignmentMovesTheWrenchToTheFootsCenterOfGravity) {
  const Model& m = testing::DefaultModel();
  KinematicsWorkspace kin(m);
  CalcBodyPoses(m, Eigen::VectorXd::Zero(m.num_dofs), &kin);
  std::vector<PlateSample> s(2);
  s[0].f_W = Vector3d(0, 0, 300);
  s[0].n_WO = (Vector3d(0.05, -0.08, 0) - m.force_plates[0].origin).cross(s[0].f_W);
  std::vector<BodyWrench> ext(m.num_bodies());
  PlateAssignment a;
  AssignPlatesToFeet(m, kin, s.data(), 2, 1.0, &a, &ext);
  EXPECT_EQ(a.foot[0], 0);  // right foot (y < 0)
  EXPECT_EQ(a.foot[1], 1);
  const int rf = m.feet[0];
  const Vector3d G = CenterOfGravity(m, kin, rf);
  // Same wrench about any point: compare the moment about the plate origin.
  const Vector3d back = ext[rf].n_WG + (G - m.force_plates[0].origin).cross(ext[rf].f_W);
  EXPECT_LT((back - s[0].n_WO).norm(), 1e-12);
  EXPECT_LT((ext[rf].f_W - s[0].f_W).norm(), 1e-15);
}

}  // namespace
}  // namespace myolive::biomech
