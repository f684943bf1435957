// The Gait2392 importer: the committed default muscle set is what the importer makes of the
// .osim file, and its path lengths and moment arms at the reference pose agree with Gait2392's
// own, computed here from the .osim geometry by an independent evaluation of OpenSim's
// kinematics of the right leg (hip flexion, knee with its translation splines).
#include "server/models/osim_import.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <pugixml.hpp>

#include <Eigen/Geometry>
#include <map>
#include <sstream>

#include "server/biomech/kinematics.h"
#include "server/biomech/muscles.h"
#include "server/models/model_loader.h"
#include "tests/shared_data.h"

namespace myolive::models {
namespace {

constexpr const char* kOsim = "models/gait2392/gait2392_thelen2003muscle.osim";

std::vector<double> Nums(const pugi::xml_node& n) {
  std::istringstream in(n.text().get());
  std::vector<double> v;
  for (double d; in >> d;) v.push_back(d);
  return v;
}
Eigen::Vector3d V3(const pugi::xml_node& n) {
  const auto v = Nums(n);
  return {v.at(0), v.at(1), v.at(2)};
}

// Gait2392's right leg at hip flexion h and knee angle k (all else at 0), in OpenSim's ground.
struct Gait2392Leg {
  explicit Gait2392Leg(const std::string& path) {
    EXPECT_TRUE(doc.load_file(path.c_str()));
    model = doc.child("OpenSimDocument").child("Model");
    for (pugi::xml_node j : model.child("JointSet").child("objects").children()) {
      const std::string name = j.attribute("name").value();
      for (pugi::xml_node f : j.child("frames").children("PhysicalOffsetFrame"))
        if (std::string(f.child("socket_parent").text().get()).find("_offset") == std::string::npos &&
            Nums(f.child("translation")) != std::vector<double>{0, 0, 0})
          offset[name] = V3(f.child("translation"));
      if (name == "knee_r")
        for (pugi::xml_node t : j.child("SpatialTransform").children("TransformAxis")) {
          const std::string a = t.attribute("name").value();
          if (a == "translation1" || a == "translation2")
            knee[a == "translation2"] = biomech::MakeCubicSpline(Nums(t.child("SimmSpline").child("x")),
                                                                  Nums(t.child("SimmSpline").child("y")));
        }
    }
  }
  static Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

  // Length of muscle `name` at (h, k).
  double Length(const std::string& name, double h, double k) const {
    const Eigen::Matrix3d Rf = Rz(h), Rt = Rz(h) * Rz(k);
    const Eigen::Vector3d hip = offset.at("hip_r");
    const Eigen::Vector3d tibia = hip + Rf * Eigen::Vector3d(knee[0].Value(k), knee[1].Value(k), 0);
    const Eigen::Vector3d talus = tibia + Rt * offset.at("ankle_r");
    const Eigen::Vector3d calcn = talus + Rt * offset.at("subtalar_r");
    const Eigen::Vector3d toes = calcn + Rt * offset.at("mtp_r");
    std::map<std::string, std::pair<Eigen::Vector3d, Eigen::Matrix3d>> frame{
        {"pelvis", {Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity()}}, {"femur_r", {hip, Rf}},
        {"tibia_r", {tibia, Rt}}, {"talus_r", {talus, Rt}}, {"calcn_r", {calcn, Rt}}, {"toes_r", {toes, Rt}}};
    for (pugi::xml_node m : model.child("ForceSet").child("objects").children()) {
      if (m.attribute("name").value() != name) continue;
      std::vector<Eigen::Vector3d> pts;
      for (pugi::xml_node p : m.child("GeometryPath").child("PathPointSet").child("objects").children()) {
        std::string body = p.child("socket_parent_frame").text().get();
        body = body.substr(body.rfind('/') + 1);
        const std::string kind = p.name();
        Eigen::Vector3d local;
        if (kind == "MovingPathPoint") {
          for (int c = 0; c < 3; ++c) {
            const pugi::xml_node s = p.child(std::string(1, "xyz"[c]).append("_location").c_str()).child("SimmSpline");
            local[c] = biomech::MakeCubicSpline(Nums(s.child("x")), Nums(s.child("y"))).Value(k);
          }
        } else {
          local = V3(p.child("location"));
        }
        if (kind == "ConditionalPathPoint") {
          const auto r = Nums(p.child("range"));
          const double q = std::string(p.child("socket_coordinate").text().get()).find("knee") != std::string::npos ? k : h;
          if (q < r[0] || q > r[1]) continue;
        }
        pts.push_back(frame.at(body).first + frame.at(body).second * local);
      }
      double L = 0;
      for (size_t i = 1; i < pts.size(); ++i) L += (pts[i] - pts[i - 1]).norm();
      return L;
    }
    ADD_FAILURE() << "no muscle " << name;
    return 0;
  }

  pugi::xml_document doc;
  pugi::xml_node model;
  std::map<std::string, Eigen::Vector3d> offset;  // joint → child origin in the parent body
  biomech::CubicSpline knee[2];
};

TEST(OsimImport, TheCommittedMuscleSetIsWhatTheImporterMakesOfGait2392) {
  MYOLIVE_REQUIRE_SHARED_DATA(path, kOsim);
  v1::ModelSpec spec = ParseModelSpecJson(R"({"name":"x"})", "x");
  spec = DefaultModelSpec();
  spec.clear_muscles();
  const biomech::Model model = BuildModel(spec, std::string_view());
  OsimImportReport report;
  const v1::MuscleSet set = ImportOsimMuscles(path, model, Gait2392Mapping(), &report);
  EXPECT_EQ(report.muscles_read, 92);
  EXPECT_EQ(report.muscles_imported, 86);
  EXPECT_EQ(report.skipped.size(), 6u);  // the trunk muscles on the torso
  ASSERT_EQ(set.muscles_size(), DefaultModelSpec().muscles_size());
  for (int i = 0; i < set.muscles_size(); ++i)
    EXPECT_TRUE(google::protobuf::util::MessageDifferencer::ApproximatelyEquals(
        set.muscles(i), DefaultModelSpec().muscles(i)))
        << set.muscles(i).name() << ": re-import with `myolive import-osim` (README, Muscles)";
  EXPECT_NE(set.attribution().find("CC BY 3.0"), std::string::npos);
}

TEST(OsimImport, ReproducesGait2392LengthsAndMomentArmsAtTheReferencePose) {
  MYOLIVE_REQUIRE_SHARED_DATA(path, kOsim);
  const Gait2392Leg leg(path);
  // Our model scaled to Gait2392's segments, so that the similarity maps have unit scale.
  biomech::Model m = BuildModel(DefaultModelSpec());
  auto ours = [&](const char* a, const char* b) {
    return (m.bodies[m.FindBody(b).value].p_PJ_ref + (a ? m.bodies[m.FindBody(a).value].p_PJ_ref : Eigen::Vector3d::Zero())).norm();
  };
  const double hip_os = leg.offset.at("hip_r").z();
  const double thigh_os = Eigen::Vector2d(leg.knee[0].Value(0), leg.knee[1].Value(0)).norm();
  const Eigen::Vector3d foot_os = leg.offset.at("subtalar_r") + leg.offset.at("mtp_r");
  Eigen::VectorXd k = m.k;
  for (int f : {0, 1, 2}) k[f] = hip_os / -m.bodies[m.FindBody("thigh_r").value].p_PJ_ref.y();
  for (const auto& [factor, value] :
       {std::pair{9, thigh_os / ours(nullptr, "shank_r")}, std::pair{10, 0.43 / ours(nullptr, "foot_r")},
        std::pair{11, foot_os.norm() / ours(nullptr, "toes_r")}, std::pair{12, foot_os.norm() / ours(nullptr, "toes_r")}})
    k[factor] = value;
  biomech::ApplyScaleFactors(k, &m);
  biomech::KinematicsWorkspace kin(m);
  biomech::MuscleWorkspace ws(m);
  biomech::CalcBodyPoses(m, Eigen::VectorXd::Zero(m.num_dofs), &kin);
  biomech::CalcMusclePaths(m, kin, &ws);
  biomech::CalcMomentArms(m, kin, &ws);
  const int hip_y = m.FindDof("thigh_r_beta").value;  // T layout = z layout: hip_r_x/y/z
  const int knee_y = m.FindDof("shank_r_beta").value;
  const double d = 1e-5;
  std::cout << "muscle        length os/ours (cm)   hip flexion arm os/ours   knee arm os/ours (cm)\n";
  for (const char* name : {"semimem_r", "bifemlh_r", "bifemsh_r", "rect_fem_r", "vas_int_r", "vas_lat_r",
                           "vas_med_r", "med_gas_r", "lat_gas_r", "soleus_r", "glut_max1_r",
                           "glut_max2_r", "glut_max3_r"}) {
    int i = -1;
    for (int q = 0; q < m.num_muscles(); ++q)
      if (m.muscles[q].name == name) i = q;
    ASSERT_GE(i, 0) << name;
    const double L = leg.Length(name, 0, 0);
    const double r_hip = -(leg.Length(name, d, 0) - leg.Length(name, -d, 0)) / (2 * d);
    const double r_knee = -(leg.Length(name, 0, d) - leg.Length(name, 0, -d)) / (2 * d);
    // OpenSim's flexion axes point right: −y here, so the arms are −J_y.
    const double our_hip = -ws.J(i, hip_y), our_knee = -ws.J(i, knee_y);
    std::printf("%-12s  %6.2f %6.2f          %6.2f %6.2f            %6.2f %6.2f\n", name, 100 * L,
                100 * ws.length[i], 100 * r_hip, 100 * our_hip, 100 * r_knee, 100 * our_knee);
    EXPECT_NEAR(ws.length[i], L, 0.01 + 0.02 * L) << name;
    EXPECT_NEAR(our_hip, r_hip, 0.004) << name;
    EXPECT_NEAR(our_knee, r_knee, 0.008) << name;
  }
}

TEST(OsimImport, RejectsWhatItCannotRead) {
  const biomech::Model model = BuildModel(DefaultModelSpec());
  const std::string dir = ::testing::TempDir();
  auto expect = [&](const std::string& xml, const std::string& what) {
    const std::string file = dir + "/bad.osim";
    FILE* f = std::fopen(file.c_str(), "w");
    std::fputs(xml.c_str(), f);
    std::fclose(f);
    try {
      ImportOsimMuscles(file, model, Gait2392Mapping());
      ADD_FAILURE() << "no error for " << what;
    } catch (const ImportError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect("<OpenSimDocument><Model", "not readable XML");
  expect("<Other/>", "not an OpenSim model file");
  expect("<OpenSimDocument><Model/></OpenSimDocument>", "the mapping names joint 'hip_l'");
  try {
    ImportOsimMuscles(dir + "/none.osim", model, Gait2392Mapping());
    ADD_FAILURE();
  } catch (const ImportError& e) {
    EXPECT_NE(std::string(e.what()).find("none.osim"), std::string::npos);
  }
}

}  // namespace
}  // namespace myolive::models
