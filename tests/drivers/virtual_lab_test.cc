#include "drivers/virtual_lab/virtual_lab.h"

#include <gtest/gtest.h>

#include <iostream>

#include "drivers/virtual_lab/motions.h"
#include "server/biomech/body_parameters.h"
#include "server/biomech/equations_of_motion.h"
#include "server/biomech/kinematics.h"
#include "tests/biomech/test_util.h"

namespace myolive::vlab {
namespace {

using Eigen::Vector3d;

SynthOptions Clean(const std::string& motion, double duration) {
  SynthOptions o;
  o.motion = motion;
  o.duration = duration;
  o.noise = false;
  o.seed = 11;
  return o;
}

// Pelvis residual of the truth: zero, the ground reactions carry the whole external load.
double MaxResidual(const Take& take) {
  return take.T.leftCols<6>().cwiseAbs().maxCoeff();
}

class EveryMotion : public ::testing::TestWithParam<const char*> {};

TEST_P(EveryMotion, TruthIsConsistent) {
  const std::string name = GetParam();
  const double duration = name == "gait" ? 16 : 7;
  const Take take = GenerateTake(testing::DefaultModel(), Clean(GetParam(), duration));
  const biomech::Model& m = take.model;
  const auto motion = MakeMotion(ParseMotion(name), m);
  EXPECT_LT(MaxResidual(take), 1e-6);
  // Starts in the reference pose: every angle zero, soles on the floor.
  EXPECT_EQ(take.z.row(0).tail(m.num_dofs - 3).cwiseAbs().maxCoeff(), 0.0);
  biomech::KinematicsWorkspace kin(m);
  int stance = 0, turning = 0;
  double worst_sliding = 0, worst_slide = 0, lowest_sole = 1;
  std::vector<double> strikes[2];
  for (const ContactEvent& e : take.events)
    if (e.strike) strikes[e.side].push_back(e.time);
  for (int f = 0; f < take.num_frames(); ++f) {
    biomech::CalcBodyPoses(m, take.z.row(f).transpose(), &kin);
    biomech::CalcBodyVelocities(m, take.zd.row(f).transpose(), &kin);
    biomech::CalcMarkerPositions(m, &kin);
    // Noise-free cameras see h(z).
    for (int i = 0; i < m.num_markers(); ++i)
      ASSERT_LT((take.markers.xyz.row(f).segment<3>(3 * i) - kin.m.segment<3>(3 * i).transpose())
                    .norm(),
                1e-12);
    for (int s = 0; s < 2; ++s) {
      const int b = m.feet[s];
      lowest_sole = std::min(lowest_sole, kin.p_WB[b].z());
      // A foot that carries load after the blend into the motion does not slide: flat, or
      // rolling about its heel (toes up), its toes' joint or its toes' tips (heel up), that
      // point stands still — but for the heel's slide to rest after it lands (kHeelSlide, at
      // most the walking speed) and the gait's turns on the spot (both feet turning).
      if (take.time[f] > kBlendEnd && take.feet[f][s].force.z() > 1) {
        const double t = take.time[f];
        if (motion->ContactAt(t).turning) {
          ++turning;
          continue;
        }
        ++stance;
        const double tilt = kin.R_WB[b](2, 0);  // > 0: toes up
        const FootContact fc = FootContactPoints(m, b);
        auto speed = [&](int body, const Vector3d& p) {
          return (kin.v_WBo[body] + kin.w_WB[body].cross(kin.R_WB[body] * p)).norm();
        };
        double v = speed(b, Vector3d::Zero());
        if (tilt > 1e-9) v = speed(b, fc.heel);
        if (tilt < -1e-9) {
          int toes = -1;
          for (int c = 0; c < m.num_bodies(); ++c) toes = m.bodies[c].parent == b ? c : toes;
          const double tip = kToeLength * biomech::BodyScale(m.bodies[b], m.k).x();
          v = std::min(speed(b, fc.ball), toes < 0 ? INFINITY : speed(toes, Vector3d(tip, 0, 0)));
        }
        bool sliding = false;
        for (const double strike : strikes[s]) sliding |= t >= strike && t < strike + kHeelSlide;
        (sliding ? worst_slide : worst_sliding) = std::max(sliding ? worst_slide : worst_sliding, v);
      }
    }
  }
  EXPECT_GT(stance, 0);
  // Loaded feet stand still (the jump's feet peel off and land over 0.12 s while loaded).
  if (name != "jump") {
    EXPECT_LT(worst_sliding, 1e-5);
  }
  if (name == "gait") {
    EXPECT_GT(turning, 100);      // the 16 s hold a turn
    EXPECT_GT(worst_slide, 0.1);  // a landing heel slides: 0.4 × the walking speed
    EXPECT_LT(worst_slide, 0.4);
  }
  EXPECT_GT(lowest_sole, 0.03);  // the ankle never goes through the floor
}

INSTANTIATE_TEST_SUITE_P(VirtualLab, EveryMotion, ::testing::Values("squat", "gait", "jump"));

TEST(VirtualLab, JumpHasFreeFlightWithZeroGroundReaction) {
  const Take take = GenerateTake(testing::DefaultModel(), Clean("jump", 7));
  int flight = 0;
  for (int f = 0; f < take.num_frames(); ++f) {
    const double load = take.feet[f][0].force.norm() + take.feet[f][1].force.norm();
    if (load == 0 && take.time[f] > kBlendEnd) {
      ++flight;
      EXPECT_LT(take.T.row(f).head<6>().norm(), 1e-6) << "t = " << take.time[f];
      EXPECT_GT(take.z(f, 2), take.z(0, 2) - 0.1);
    }
  }
  EXPECT_GT(flight, 20);  // two jumps of about 0.16 s each
}

// Gait: every loaded foot's centre of pressure lies under that foot, heel to toes and within
// its width; the vertical ground reaction has walking's two humps (1.1–1.3 BW); each plate
// carries one stance of one foot per pass (going out plate 1 the right, plate 2 the left;
// coming back, turned about the plates' centre, the other way round).
TEST(VirtualLab, GaitCentresOfPressureLieUnderTheFeet) {
  const Take take = GenerateTake(testing::DefaultModel(), Clean("gait", 20));
  const biomech::Model& m = take.model;
  biomech::KinematicsWorkspace kin(m);
  Eigen::Vector2d lo(1, 1), hi(-1, -1);
  double heaviest = 0;
  int stances[2] = {0, 0};  // per plate
  for (int f = 0; f < take.num_frames(); ++f) {
    biomech::CalcBodyPoses(m, take.z.row(f).transpose(), &kin);
    Vector3d total = Vector3d::Zero();
    for (int s = 0; s < 2; ++s) {
      const FootTruth& foot = take.feet[f][s];
      total += foot.force;
      if (foot.plate >= 0) {
        const bool back = take.time[f] > 10;  // (the pass out ends at 8 s, the turn at 12 s)
        EXPECT_EQ(foot.plate, back ? 1 - s : s) << "t=" << take.time[f];
        if (f == 0 || take.feet[f - 1][s].plate != foot.plate) ++stances[foot.plate];
      }
      if (foot.force.z() < 50) continue;
      const int b = m.feet[s];
      const Vector3d scale = biomech::BodyScale(m.bodies[b], m.k);
      Vector3d at = kin.R_WB[b].transpose() * (foot.cop - kin.p_WB[b]);
      at.x() /= scale.x(), at.y() *= s == 0 ? 1 : -1;  // reference foot lengths; + medial
      lo = lo.cwiseMin(at.head<2>()), hi = hi.cwiseMax(at.head<2>());
    }
    heaviest = std::max(heaviest, total.z() / (biomech::TotalMass(m) * 9.81));
  }
  std::printf("gait CoP in the foot (reference lengths, m): x %.3f…%.3f, medial %.3f…%.3f; "
              "peak vertical reaction %.2f BW\n", lo.x(), hi.x(), lo.y(), hi.y(), heaviest);
  EXPECT_GT(lo.x(), -0.06);  // the heel at −0.05 (the foot's capsule)
  EXPECT_LT(hi.x(), 0.19);   // the toes' joint at 0.10, their tip at ~0.17
  EXPECT_GT(lo.y(), -0.03);
  EXPECT_LT(hi.y(), 0.03);
  EXPECT_GT(heaviest, 1.05);
  EXPECT_LT(heaviest, 1.4);
  const int passes = 2;  // 20 s: out, the turn, and most of the way back
  EXPECT_EQ(stances[0], passes);
  EXPECT_EQ(stances[1], passes);
}

TEST(VirtualLab, SameSeedSameTake) {
  SynthOptions o = Clean("squat", 3);
  o.noise = true;
  o.ghosts = 3;
  o.occlusion = 0.1;
  const Take a = GenerateTake(testing::DefaultModel(), o);
  const Take b = GenerateTake(testing::DefaultModel(), o);
  EXPECT_TRUE(a.markers.xyz.isApprox(b.markers.xyz) ||
              (a.markers.xyz.array().isNaN() == b.markers.xyz.array().isNaN()).all());
  EXPECT_EQ(a.plates, b.plates);
  o.seed = 12;
  const Take c = GenerateTake(testing::DefaultModel(), o);
  EXPECT_NE(a.plates, c.plates);
}

TEST(VirtualLab, NoiseHasThePaperStatistics) {
  SynthOptions o = Clean("squat", 30);
  o.noise = true;
  const Take noisy = GenerateTake(testing::DefaultModel(), o);
  const Take clean = GenerateTake(testing::DefaultModel(), Clean("squat", 30));
  const Eigen::MatrixXd dm = noisy.markers.xyz - clean.markers.xyz;
  const double sd = std::sqrt(dm.array().square().mean());
  EXPECT_NEAR(sd, 10e-3, 0.2e-3);  // skin artefact σ 10 mm (+ 0.02 mm camera)
  // Low-passed at 1 Hz: successive frames differ by far less than σ.
  const double step = std::sqrt((dm.bottomRows(dm.rows() - 1) - dm.topRows(dm.rows() - 1))
                                    .array().square().mean());
  EXPECT_LT(step, 1e-3);
  const Eigen::MatrixXd dp = noisy.plates - clean.plates;
  EXPECT_NEAR(std::sqrt(dp.array().square().mean()), 0.3, 0.02);
}

TEST(VirtualLab, OcclusionGhostsAndUnlabeled) {
  SynthOptions o = Clean("gait", 5);
  o.occlusion = 0.1;
  o.ghosts = 5;
  o.unlabeled = true;
  o.occlusion_burst = 0.5;
  o.occlusion_burst_at = 2.0;
  const Take t = GenerateTake(testing::DefaultModel(), o);
  const int nm = t.model.num_markers();
  ASSERT_EQ(t.markers.num_markers(), nm + 5);
  int hidden = 0, ghosts = 0, total = 0;
  for (int f = 0; f < t.num_frames(); ++f) {
    int seen = 0;
    for (const auto& l : t.labels[f]) {
      seen += !l.empty() && l != "ghost";
      ghosts += l == "ghost";
    }
    const bool burst = t.time[f] >= 2.0 && t.time[f] < 2.5;
    if (burst) EXPECT_EQ(seen, 0);
    else hidden += nm - seen, total += nm;
    // Points sit in the first columns; the rest are empty.
    for (int c = 0; c < nm + 5; ++c)
      EXPECT_EQ(t.labels[f][c].empty(), std::isnan(t.markers.xyz(f, 3 * c)));
  }
  EXPECT_NEAR(static_cast<double>(hidden) / total, 0.1, 0.01);
  EXPECT_EQ(ghosts, 5 * t.num_frames());
}

TEST(VirtualLab, BadOptionsAreRejected) {
  SynthOptions o = Clean("squat", 1);
  o.motion = "dance";
  EXPECT_THROW(GenerateTake(testing::DefaultModel(), o), std::invalid_argument);
  o = Clean("squat", -1);
  EXPECT_THROW(GenerateTake(testing::DefaultModel(), o), std::invalid_argument);
  o = Clean("squat", 1);
  o.occlusion = 1.5;
  EXPECT_THROW(GenerateTake(testing::DefaultModel(), o), std::invalid_argument);
}

// Power balance along the virtual lab's motions: Tᵀẏ plus the ground reactions' power equals
// d/dt (kinetic + potential energy), the derivative by central differences of the energy.
TEST(VirtualLab, PowerBalance) {
  biomech::Model model = testing::DefaultModel();
  for (const char* name : {"squat", "gait", "jump", "treadmill"}) {
    const auto motion = MakeMotion(ParseMotion(name), model);
    const bool treadmill = std::string(name) == "treadmill";
    biomech::KinematicsWorkspace kin(model);
    biomech::DynamicsWorkspace dyn(model);
    biomech::EquationsOfMotion eom(model);
    FrameTruth ft;
    auto energy = [&](double t) {
      CalcFrameTruth(model, *motion, t, &kin, &dyn, &ft);
      return testing::MechanicalEnergy(model, kin);
    };
    // (The treadmill also where its middle cycle repeats, from 15.7 s, and across the seam.)
    // (The gait through its first turn, 8–12 s.)
    for (double t = 1.7; t < (treadmill ? 24 : std::string(name) == "gait" ? 13 : 6); t += 0.37) {
      // Not within the pose stencil's reach of a strike or a lift (where z⃛ jumps: the stencil's
      // O(h·Δz⃛), which the feet's reaction absorbs, would be in P).
      // Nor at the end of a heel strike's slide and loading (kHeelSlide and 0.12 s after it) or
      // the start of the toes' roll (0.06 s before the lift).
      bool knot = false;
      for (double back : {0.0, kHeelSlide, 0.12, -0.06}) {
        const Contact c = motion->ContactAt(t - back);
        for (double d : {-0.005, 0.005})
          for (int s = 0; s < 2; ++s) knot |= motion->ContactAt(t - back + d).on_ground[s] != c.on_ground[s];
      }
      if (knot) continue;
      CalcFrameTruth(model, *motion, t, &kin, &dyn, &ft);
      biomech::CalcEquationsOfMotion(model, kin, ft.zd, dyn.external, &eom);
      double P = ft.T.dot(eom.B * ft.zd);
      for (int b = 0; b < model.num_bodies(); ++b) {
        const Vector3d vG = kin.v_WBo[b] + kin.w_WB[b].cross(kin.R_WB[b] * model.bodies[b].p_BG);
        P += dyn.external[b].f_W.dot(vG) + dyn.external[b].n_WG.dot(kin.w_WB[b]);
      }
      // 4th-order stencil: the gait's energy has a large third derivative (swinging legs).
      const double h = 3e-4;
      const double dE =
          (8 * (energy(t + h) - energy(t - h)) - (energy(t + 2 * h) - energy(t - 2 * h))) /
          (12 * h);
      // The gait's centre-of-mass target is a kernel-smoothed grid whose high derivatives
      // limit this finite-difference check to ~3e-7 of the power scale m·g·(1 m/s).
      const double scale = std::string(name) == "gait" || treadmill ? biomech::TotalMass(model) * 9.81 : 10;
      EXPECT_NEAR(P, dE, 1e-6 * (scale + std::abs(dE))) << name << " t = " << t;
    }
  }
}

// The treadmill: walking in place on the two plates as split belts at the walking speed, the
// stance foot carried by its belt, every loaded foot over a belt, two cross-steps per cycle
// (a foot on the other belt, sharing it with the other foot in double support).
TEST(VirtualLab, TreadmillWalksInPlaceOnTheBeltsWithCrossSteps) {
  SynthOptions o = Clean("treadmill", 40);
  const Take take = GenerateTake(testing::DefaultModel(), o);
  const biomech::Model& m = take.model;
  double v_min = INFINITY, v_max = -INFINITY, x_min = INFINITY, x_max = -INFINITY;
  int shared_frames = 0, episodes = 0, carried = 0, stance = 0;
  bool was_shared = false;
  biomech::KinematicsWorkspace kin(m);
  for (int f = 0; f < take.num_frames(); ++f) {
    const double t = take.time[f];
    const auto& feet = take.feet[f];
    for (int s = 0; s < 2; ++s) {
      if (feet[s].force.z() > 1) {
        EXPECT_GE(feet[s].plate, 0) << "t = " << t << " side " << s << ": off the belts";
      }
    }
    const bool shared = feet[0].force.z() > 1 && feet[1].force.z() > 1 && feet[0].plate == feet[1].plate;
    shared_frames += shared;
    episodes += shared && !was_shared;
    was_shared = shared;
    if (t < 6) continue;  // walking from here
    const double v = take.ground_velocity(f, 0);
    v_min = std::min(v_min, v), v_max = std::max(v_max, v);
    x_min = std::min(x_min, take.z(f, 0)), x_max = std::max(x_max, take.z(f, 0));
    // A foot flat on its belt moves with it.
    biomech::CalcBodyPoses(m, take.z.row(f).transpose(), &kin);
    biomech::CalcBodyVelocities(m, take.zd.row(f).transpose(), &kin);
    for (int s = 0; s < 2; ++s) {
      const int b = m.feet[s];
      if (feet[s].force.z() < 300 || std::abs(kin.R_WB[b](2, 0)) > 1e-3) continue;
      ++stance;
      carried += std::abs(kin.v_WBo[b].x() - v) < 0.01 && std::abs(kin.v_WBo[b].z()) < 0.01;
    }
  }
  EXPECT_LT(v_max, -0.5);                       // the belts run backwards at a walking speed
  EXPECT_LT(v_max - v_min, 0.01 * -v_min) << v_min << " … " << v_max;  // and steadily
  EXPECT_GT(x_min, -0.45);  // the pelvis stays over the plates
  EXPECT_LT(x_max, 0.45);
  EXPECT_GT(stance, 100);
  EXPECT_EQ(carried, stance);
  // Cross-steps: 2 per 6.6-s cycle once walking (5 cycles and a half in 36.5 s), each sharing
  // a belt twice: as it lands beside the other foot, and as the other foot lands back beside it.
  EXPECT_GE(episodes, 20);
  EXPECT_LE(episodes, 24);
  std::cout << episodes << " shared-belt episodes (" << shared_frames << " frames); belt " << v_min << " … " << v_max
            << " m/s; pelvis x " << x_min << " … " << x_max << " m\n";
}

}  // namespace
}  // namespace myolive::vlab
