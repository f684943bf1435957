#include "server/biomech/body_parameters.h"

#include <gtest/gtest.h>

#include "tests/biomech/test_util.h"

namespace myolive::biomech {
namespace {

using testing::DefaultModel;

TEST(BodyParameters, ScalingRule) {
  Model m = DefaultModel();
  Eigen::VectorXd k = Eigen::VectorXd::Constant(17, 1.1);
  ApplyScaleFactors(k, &m);
  ScaleBodySegmentParameters(0, &m);  // uniform density
  const Body& t = m.body(m.FindBody("thigh_r"));
  EXPECT_NEAR(t.mass, t.mass_ref * 1.331, 1e-12);
  EXPECT_LT((t.I_BG - t.I_BG_ref * 1.331 * 1.21).norm(), 1e-12);  // m k²
  EXPECT_LT((t.p_BG - 1.1 * t.p_BG_ref).norm(), 1e-15);
  ScaleBodySegmentParameters(80, &m);
  EXPECT_NEAR(TotalMass(m), 80, 1e-9);
  // Anisotropic: stretching only along z leaves Izz's share from x and y moments alone.
  Model a = DefaultModel();
  Eigen::VectorXd kz = Eigen::VectorXd::Ones(17);
  kz[2] = 2.0;  // pelvis z (k3)
  ApplyScaleFactors(kz, &a);
  ScaleBodySegmentParameters(0, &a);
  const Body& p = a.body(a.FindBody("pelvis"));
  const Eigen::Vector3d I0 = p.I_BG_ref.diagonal();
  const double Sxx = 0.5 * (I0[1] + I0[2] - I0[0]), Syy = 0.5 * (I0[0] + I0[2] - I0[1]),
               Szz = 0.5 * (I0[0] + I0[1] - I0[2]);
  EXPECT_NEAR(p.I_BG(2, 2), 2.0 * (Sxx + Syy), 1e-12);
  EXPECT_NEAR(p.I_BG(0, 0), 2.0 * (Syy + 4 * Szz), 1e-12);
}

}  // namespace
}  // namespace myolive::biomech
