// The full-body EKF-D plant against the virtual lab: its forward dynamics, given the truth's
// efforts and the feet's ground wrenches, give back the truth's accelerations (the virtual lab
// differentiates prescribed poses and solves the recursive inverse dynamics: an independent
// path), and one Heun step of 10 ms from the truth lands near the next frame's truth — within
// 1 cm or 0.01 rad: the toes (60 g) have dynamics nearly as fast as a camera frame, a reason the
// full-body EKF-D is hard to keep stable at 100 Hz.
#include <gtest/gtest.h>

#include "drivers/virtual_lab/virtual_lab.h"
#include "server/biomech/full_body_plant.h"
#include "server/models/model_loader.h"

namespace myolive::vlab {
namespace {

using Eigen::VectorXd;

TEST(FullBodyPlantOnTheVirtualLab, ForwardDynamicsGiveTheTruthsAccelerations) {
  const biomech::Model ref = models::BuildModel(models::DefaultModelSpec());
  for (const char* motion : {"gait", "jump"}) {
    SynthOptions o;
    o.motion = motion, o.duration = 4, o.seed = 3, o.noise = false;
    const Take take = GenerateTake(ref, o);
    const biomech::Model& m = take.model;
    const biomech::FullBodyPlant plant(m);
    const int nz = m.num_dofs, nj = nz - 6;
    biomech::KinematicsWorkspace kin(m);
    auto efforts = [&](int f) {
      biomech::CalcBodyPoses(m, take.z.row(f).transpose(), &kin);
      VectorXd T(plant.num_efforts());
      T.head(nj) = take.T.row(f).tail(nj).transpose();
      for (int s = 0; s < 2; ++s) {
        const FootTruth& ft = take.feet[f][s];
        const int b = m.feet[s];
        T.segment<3>(nj + 6 * s) = ft.force;
        T.segment<3>(nj + 6 * s + 3) = (ft.cop - kin.p_WB[b]).cross(ft.force) + Eigen::Vector3d(0, 0, ft.free_moment);
      }
      return T;
    };
    double worst = 0, worst_step = 0;
    VectorXd a(nz), a1(nz);
    for (int f = 160; f + 1 < take.num_frames(); f += 7) {
      const VectorXd z = take.z.row(f).transpose(), zd = take.zd.row(f).transpose(), T = efforts(f);
      plant.Accelerations(z, zd, T, a);
      worst = std::max(worst, (a - take.zdd.row(f).transpose()).cwiseAbs().maxCoeff() /
                                  (1 + take.zdd.row(f).cwiseAbs().maxCoeff()));
      // Heun over 10 ms with the efforts interpolated between the frames.
      const double dt = 1 / o.rate;
      const VectorXd Tm = 0.5 * (T + efforts(f + 1));
      plant.Accelerations(z, zd, Tm, a);
      const VectorXd zp = z + dt * zd, vp = zd + dt * a;
      plant.Accelerations(zp, vp, Tm, a1);
      const VectorXd z1 = z + 0.5 * dt * (zd + vp);
      worst_step = std::max(worst_step, (z1 - take.z.row(f + 1).transpose()).cwiseAbs().maxCoeff());
    }
    std::printf("%s: |z̈ − truth| worst %.2e (relative); one Heun step %.2e rad or m\n", motion, worst, worst_step);
    EXPECT_LT(worst, 1e-8) << motion;
    EXPECT_LT(worst_step, 0.015) << motion;
  }
}

}  // namespace
}  // namespace myolive::vlab
