// The muscle stage on virtual-lab gait and squat (exact kinematics and ground reactions): the
// optimizer's KKT conditions and agreement with an independent solver on every frame, the
// free-body balance of thigh, shank and foot with the joint reactions, muscle forces and
// reserves, and the peak hip and knee reactions in body weights against the walking range.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "drivers/virtual_lab/motions.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "server/biomech/muscle_analysis.h"
#include "server/models/model_loader.h"
#include "tests/biomech/qp_reference.h"

namespace myolive::vlab {
namespace {

struct TakeRun {
  biomech::Model model;
  double weight = 0;
  std::vector<double> time;
  Eigen::MatrixXd activation, hip, knee;  // per frame; reactions: |force| in body weights
  std::vector<double> right_fz;            // vertical ground reaction on the right foot, N
};

// Calls check(kin, dyn, muscles) on every frame of a take.
template <class Check>
TakeRun RunTake(const std::string& motion, double duration, Check&& check) {
  const biomech::Model ref = models::BuildModel(models::DefaultModelSpec());
  SynthOptions o;
  o.motion = motion;
  o.duration = duration;
  o.seed = 3;
  const Take take = GenerateTake(ref, o);
  TakeRun run{take.model};
  for (const auto& b : run.model.bodies) run.weight += b.mass * 9.81;
  const auto m = MakeMotion(motion == "gait" ? MotionKind::kGait : MotionKind::kSquat, run.model);
  biomech::KinematicsWorkspace kin(run.model);
  biomech::DynamicsWorkspace dyn(run.model);
  biomech::MuscleAnalysis mus(run.model);
  FrameTruth truth;
  const int n = take.num_frames();
  run.activation.resize(n, run.model.num_muscles());
  run.hip.resize(n, 2), run.knee.resize(n, 2);
  for (int i = 0; i < n; ++i) {
    CalcFrameTruth(run.model, *m, take.time[i], &kin, &dyn, &truth);
    biomech::SolveInverseDynamics(run.model, kin, truth.zd, truth.zdd, &dyn);
    const auto status = mus.Run(run.model, kin, dyn);
    EXPECT_TRUE(status == biomech::StaticOptimizationStatus::kConverged ||
                status == biomech::StaticOptimizationStatus::kReservesNeeded)
        << motion << " t=" << take.time[i] << ": " << biomech::ToString(status);
    check(kin, dyn, mus);
    run.time.push_back(take.time[i]);
    run.right_fz.push_back(truth.feet[0].force.z());
    run.activation.row(i) = mus.activations();
    for (size_t j = 0; j < mus.reaction_bodies().size(); ++j) {
      const std::string& joint = run.model.bodies[mus.reaction_bodies()[j]].joint_name;
      const int side = joint.back() == 'l';
      const double f = mus.reactions()[j].force_B.norm() / run.weight;
      if (joint.rfind("hip", 0) == 0) run.hip(i, side) = f;
      if (joint.rfind("knee", 0) == 0) run.knee(i, side) = f;
    }
  }
  return run;
}

void ExpectOptimal(const biomech::MuscleAnalysis& mus) {
  testing::ExpectKkt(mus.optimizer(), mus.actuated_efforts());
  const Eigen::VectorXd x = testing::DualNewton(mus.optimizer().scaled_A(), mus.actuated_efforts(),
                                                static_cast<int>(mus.forces().size()));
  EXPECT_LT((x - mus.optimizer().x()).lpNorm<Eigen::Infinity>(), 1e-6);
}

TEST(MusclesOnTheVirtualLab, EveryGaitAndSquatFrameIsOptimal) {
  for (const char* motion : {"gait", "squat"})
    RunTake(motion, 6, [](const auto&, const auto&, const biomech::MuscleAnalysis& mus) { ExpectOptimal(mus); });
}

TEST(MusclesOnTheVirtualLab, JointReactionsBalanceEachSegment) {
  // Newton–Euler for thigh, shank and foot alone: the reaction from the proximal joint, minus the
  // one the body passes on distally, the muscles' pulls on the body's path points, the reserves,
  // gravity and the ground = m a_G and the rate of angular momentum about G.
  double worst_f = 0, worst_m = 0;
  const biomech::Model ref = models::BuildModel(models::DefaultModelSpec());
  SynthOptions o;
  o.motion = "gait";
  o.duration = 3;
  o.seed = 5;
  const Take take = GenerateTake(ref, o);
  const biomech::Model& m = take.model;
  const auto motion = MakeMotion(MotionKind::kGait, m);
  biomech::KinematicsWorkspace kin(m);
  biomech::DynamicsWorkspace dyn(m);
  biomech::MuscleAnalysis mus(m);
  FrameTruth truth;
  auto reaction_of = [&](int body) -> int {
    for (size_t j = 0; j < mus.reaction_bodies().size(); ++j)
      if (mus.reaction_bodies()[j] == body) return static_cast<int>(j);
    return -1;
  };
  for (int i = 0; i < take.num_frames(); i += 5) {
    CalcFrameTruth(m, *motion, take.time[i], &kin, &dyn, &truth);
    biomech::SolveInverseDynamics(m, kin, truth.zd, truth.zdd, &dyn);
    mus.Run(m, kin, dyn);
    for (const char* name : {"thigh_r", "shank_r", "foot_l"}) {
      const int b = m.FindBody(name).value;
      const biomech::Body& B = m.bodies[b];
      const Eigen::Matrix3d& R = kin.R_WB[b];
      const Eigen::Vector3d G = kin.p_WB[b] + R * B.p_BG;
      Eigen::Vector3d F = B.mass * m.gravity + dyn.external[b].f_W;
      Eigen::Vector3d M = dyn.external[b].n_WG;
      auto add = [&](const Eigen::Vector3d& f, const Eigen::Vector3d& at, const Eigen::Vector3d& couple) {
        F += f;
        M += (at - G).cross(f) + couple;
      };
      // Joint reactions (on the child, child axes, about the centre) and reserves, both sides.
      auto joint_load = [&](int child, double sign) {
        const int j = reaction_of(child);
        Eigen::Vector3d reserve = Eigen::Vector3d::Zero();
        for (size_t a = 0; a < m.actuated_efforts.size(); ++a)
          if (m.dof_body[m.actuated_efforts[a]] == child)
            reserve[m.actuated_efforts[a] - m.bodies[child].first_dof] += mus.reserves()[a];
        Eigen::Vector3d f = Eigen::Vector3d::Zero(), n = kin.R_WB[m.bodies[child].parent] * reserve;
        if (j >= 0) {
          f = kin.R_WB[child] * mus.reactions()[j].force_B;
          n += kin.R_WB[child] * mus.reactions()[j].moment_B;
        } else {
          // The toes: no reaction output; the net joint load (reserve included) minus the muscles.
          f = dyn.f_WJ[child], n = dyn.n_WJ[child];
          biomech::ForEachMuscleForce(m, mus.paths(), mus.forces(), [&](int k, const Eigen::Vector3d& pull) {
            if (m.muscle_points[k].body == child) f -= pull, n -= (mus.paths().p_W.col(k) - kin.p_WB[child]).cross(pull);
          });
        }
        add(sign * f, kin.p_WB[child], sign * n);
      };
      joint_load(b, 1.0);
      for (int c = 0; c < m.num_bodies(); ++c)
        if (m.bodies[c].parent == b) joint_load(c, -1.0);
      biomech::ForEachMuscleForce(m, mus.paths(), mus.forces(), [&](int k, const Eigen::Vector3d& pull) {
        if (m.muscle_points[k].body == b) add(pull, mus.paths().p_W.col(k), Eigen::Vector3d::Zero());
      });
      // m a_G and d/dt (I ω) about G.
      const Eigen::Vector3d rG = R * B.p_BG, w = kin.w_WB[b], al = dyn.alpha_WB[b];
      const Eigen::Vector3d aG = dyn.a_WBo[b] + al.cross(rG) + w.cross(w.cross(rG));
      const Eigen::Matrix3d I = R * B.I_BG * R.transpose();
      const Eigen::Vector3d Hdot = I * al + w.cross(I * w);
      worst_f = std::max(worst_f, (F - B.mass * aG).norm());
      worst_m = std::max(worst_m, (M - Hdot).norm());
      EXPECT_LT((F - B.mass * aG).norm(), 1e-6) << name << " t=" << take.time[i];
      EXPECT_LT((M - Hdot).norm(), 1e-6) << name << " t=" << take.time[i];
    }
  }
  std::cout << "free-body balance residuals: force " << worst_f << " N, moment " << worst_m << " N·m\n";
}

TEST(MusclesOnTheVirtualLab, GaitActivationsAndReactionsAreInTheRangeOfWalking) {
  const TakeRun run = RunTake("gait", 8, [](const auto&, const auto&, const auto&) {});
  Eigen::Index hip_frame, knee_frame, hip_side, knee_side;
  const double hip = run.hip.maxCoeff(&hip_frame, &hip_side), knee = run.knee.maxCoeff(&knee_frame, &knee_side);
  const char* sides[2] = {"right", "left"};
  std::printf("peak joint-reaction forces over 8 s of gait: hip %.2f BW (%s, t = %.2f s), knee %.2f BW (%s, t = %.2f s)\n",
              hip, sides[hip_side], run.time[hip_frame], knee, sides[knee_side], run.time[knee_frame]);
  // Walking: hip 2.5–5 BW, knee 2–4 BW (instrumented implants 2.2–3 BW; static-optimization
  // models with generic geometry up to about 5 and 4 BW).
  // The virtual lab's gait (stance knee 16–44°, heel strike and heel rise, the centre of
  // pressure on the support foot) peaks at 4.3 BW hip, in terminal stance, and 4.3 BW knee in
  // the leading leg's loading response as the trailing foot's toes roll off (3.9 BW before the
  // toes rolled: their push's inertia goes mostly to the leading foot, whose share of the load
  // the virtual lab sets by the centre of pressure).
  EXPECT_GT(hip, 2.5);
  EXPECT_LT(hip, 5.0);
  EXPECT_GT(knee, 2.0);
  EXPECT_LT(knee, 4.5);
  // Right heel strikes (vertical force rising through 20 N), then each muscle's mean activation
  // over the gait cycle in 10 % bins (0 % = heel strike; stance ends near 60 %).
  std::vector<int> strikes;
  for (size_t i = 1; i < run.right_fz.size(); ++i)
    if (run.right_fz[i - 1] < 20 && run.right_fz[i] >= 20) strikes.push_back(static_cast<int>(i));
  ASSERT_GE(strikes.size(), 3u) << "gait cycles";
  int toe_off = 0;
  for (int i = strikes[0]; i < strikes[1]; ++i) if (run.right_fz[i] >= 20) toe_off = i;
  std::printf("right toe-off at %.0f %% of the cycle; mean activation per 10 %% of the cycle:\n",
              100.0 * (toe_off - strikes[0]) / (strikes[1] - strikes[0]));
  for (const char* name : {"soleus_r", "med_gas_r", "vas_lat_r", "rect_fem_r", "glut_med1_r",
                           "glut_max2_r", "semimem_r", "bifemlh_r", "tib_ant_r", "iliacus_r"}) {
    int m = -1;
    for (int q = 0; q < run.model.num_muscles(); ++q)
      if (run.model.muscles[q].name == name) m = q;
    ASSERT_GE(m, 0);
    double bins[10] = {0}, counts[10] = {0};
    for (size_t c = 0; c + 1 < strikes.size(); ++c)
      for (int i = strikes[c]; i < strikes[c + 1]; ++i) {
        const int bin = 10 * (i - strikes[c]) / (strikes[c + 1] - strikes[c]);
        bins[bin] += run.activation(i, m), counts[bin] += 1;
      }
    std::printf("  %-12s", name);
    for (int b = 0; b < 10; ++b) std::printf(" %.2f", bins[b] / counts[b]);
    std::printf("\n");
  }
}

}  // namespace
}  // namespace myolive::vlab
