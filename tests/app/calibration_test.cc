// Calibration, clinical variables and `compare` through the CLI: the virtual lab (known truth:
// wand markers placed off their nominal positions, takes that start mid-stride, OpenSim-style
// per-foot loads) and the real Plug-in Gait and OpenSim recordings in ../shared/data.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>
#include <cstring>
#include <map>

#include "drivers/replay/kinematics_file.h"
#include "myolive/v1/subject.pb.h"
#include "myolive/v1/summary.pb.h"
#include "server/biomech/clinical.h"
#include "server/biomech/kinematics.h"
#include "server/models/model_loader.h"
#include "server/pipeline/calibration.h"
#include "formats/opensim_files.h"
#include "tests/app/run_cli.h"
#include "tests/shared_data.h"

namespace myolive {
namespace {

namespace fs = std::filesystem;
using testing::ReadAll;
using testing::RunCli;

// The truth's subject: the default model with the protocol and the take's scale factors.
biomech::Model TruthModel(const std::string& dir, const std::string& protocol) {
  v1::SynthInfo info;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(ReadAll(dir + "/subject.json"), &info).ok());
  biomech::Model m = models::BuildModel(models::DefaultModelSpec(), protocol);
  Eigen::VectorXd k(m.num_scale_factors);
  for (int i = 0; i < k.size(); ++i) k[i] = info.subject().scale_factors(i);
  biomech::ApplyScaleFactors(k, &m);
  return m;
}

// The clinical angles (degrees) and axial rotations of a kinematics file, by the library.
struct Angles {
  std::vector<double> time;
  Eigen::MatrixXd clinical;  // frames × kClinicalCount (kinetics NaN)
  Eigen::MatrixXd axial;     // frames × 4
};
Angles AnglesOf(const biomech::Model& model, const std::string& sto) {
  const replay::Kinematics k = replay::KinematicsFromStorage(model, files::ReadStorageFile(sto));
  const biomech::ClinicalModel c = biomech::MakeClinicalModel(model);
  biomech::KinematicsWorkspace kin(model);
  Angles a;
  a.time = k.time;
  a.clinical.resize(k.z.rows(), biomech::kClinicalCount);
  a.axial.resize(k.z.rows(), 4);
  Eigen::VectorXd row(biomech::kClinicalCount);
  for (int f = 0; f < k.z.rows(); ++f) {
    biomech::CalcBodyPoses(model, k.z.row(f).transpose(), &kin);
    biomech::CalcClinical(model, c, kin, nullptr, 70, row);
    a.clinical.row(f) = row;
    const auto ax = biomech::AxialRotationsToPelvis(c, kin);
    for (int i = 0; i < 4; ++i) a.axial(f, i) = ax[i];
  }
  return a;
}

// Wand markers placed up to 5 cm off their nominal positions, a different placement per take,
// and the take's own static trial: after calibration every segment's axial rotation within 5°
// of the truth, and the clinical angles within 1° RMS of the truth's (the same library on the
// true poses), noise-free.
TEST(VirtualLab, WandsOffTheirPlacesCalibrateToTheTruth) {
  for (int seed : {5, 6}) {
    const std::string d = (fs::temp_directory_path() / ("myolive_wands_" + std::to_string(seed))).string();
    fs::remove_all(d);
    ASSERT_EQ(RunCli("synth --motion gait --duration 5 --seed " + std::to_string(seed) +
                  " --protocol plug_in_gait_lower_body --wand-offset 50 --no-noise --out " + d),
              0);
    std::string log;
    ASSERT_EQ(RunCli("process --markers " + d + "/markers.trc --forces " + d + "/forces.mot --static " + d +
                      "/static.trc --protocol plug_in_gait_lower_body --mass 70 --out " + d + "/out",
                  &log),
              0)
        << log;
    const biomech::Model truth_model = TruthModel(d, "plug_in_gait_lower_body");
    const Angles truth = AnglesOf(truth_model, d + "/truth.sto");
    const files::TimeSeries ours = files::ReadStorageFile(d + "/out/clinical.sto");
    const Angles ours_axial = AnglesOf(truth_model, d + "/out/kinematics.mot");
    ASSERT_EQ(ours.num_rows(), truth.clinical.rows());
    const std::vector<std::string> names = biomech::ClinicalNames();
    double worst_rms = 0;
    std::string worst;
    for (int v = 0; v < biomech::kClinicalCount; ++v) {
      const int in_side = v % biomech::kClinicalPerSide;
      if (in_side >= biomech::kHipMoment || in_side == biomech::kFootProgressAngles ||
          in_side == biomech::kFootProgressAngles + 1)
        continue;  // angles only; foot progression's pitch and roll are not Plug-in Gait's
      const Eigen::VectorXd e = ours.data.col(ours.Column(names[v])) - truth.clinical.col(v);
      const double rms = std::sqrt(e.squaredNorm() / e.size());
      if (rms > worst_rms) worst_rms = rms, worst = names[v];
      EXPECT_LT(rms, 1.0) << names[v] << " seed " << seed;
    }
    for (int i = 0; i < 4; ++i) {
      const double mean = (ours_axial.axial.col(i) - truth.axial.col(i)).mean();
      EXPECT_LT(std::abs(mean), 5.0) << "segment " << i << " seed " << seed;
      std::printf("seed %d segment %d: axial rotation %+.2f deg from the truth's on average\n", seed, i, mean);
    }
    std::printf("seed %d: clinical angles against the truth, worst RMS %.3f deg (%s)\n", seed, worst_rms, worst.c_str());
  }
}

// A labeled walking take whose first frame is mid-stride, calibrated on its static trial,
// tracks from its first frame.
TEST(VirtualLab, MidStrideLabeledTakeTracksFromItsFirstFrames) {
  const std::string d = (fs::temp_directory_path() / "myolive_midstride").string();
  fs::remove_all(d);
  ASSERT_EQ(RunCli("synth --motion gait --duration 6 --start 3.37 --seed 9 --protocol plug_in_gait_lower_body --out " + d), 0);
  std::string log;
  ASSERT_EQ(RunCli("process --markers " + d + "/markers.trc --forces " + d + "/forces.mot --static " + d +
                    "/static.trc --protocol plug_in_gait_lower_body --out " + d + "/out",
                &log),
            0)
      << log;
  const std::string s = ReadAll(d + "/out/summary.json");
  v1::ProcessSummary summary;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(s, &summary).ok()) << s;
  EXPECT_EQ(summary.tracked_frames(), summary.frames()) << s;
  EXPECT_LT(summary.first_tracked_time(), 3.37 + 0.02) << s;
  EXPECT_EQ(summary.plausibility(), "plausible") << s;
  EXPECT_GT(summary.calibration_size(), 0);
}

// A take that cannot be tracked exits 1 and says which check failed, by how much, which marker.
TEST(Process, UntrackableTakeExitsNamingWhy) {
  const std::string d = (fs::temp_directory_path() / "myolive_untrackable").string();
  fs::remove_all(d);
  ASSERT_EQ(RunCli("synth --motion squat --duration 2 --seed 4 --protocol plug_in_gait_lower_body --out " + d), 0);
  // The labels shuffled: every marker is named after another.
  files::MarkerTable t = files::ReadTrcFile(d + "/markers.trc");
  std::mt19937_64 rng(1);
  std::shuffle(t.names.begin(), t.names.end(), rng);
  files::WriteTrcFile(d + "/shuffled.trc", t);
  std::string log;
  EXPECT_EQ(RunCli("process --markers " + d + "/shuffled.trc --static " + d +
                    "/static.trc --protocol plug_in_gait_lower_body --out " + d + "/out",
                &log),
            1)
      << log;
  EXPECT_NE(log.find("no frame could be tracked"), std::string::npos) << log;
  EXPECT_NE(log.find("worst marker"), std::string::npos) << log;
  EXPECT_NE(log.find("limit"), std::string::npos) << log;
}

// Tracked but implausible says so: a subject whose stored calibration has the right shank's
// markers placed as if the shank were turned 80° about its axis tracks every frame — the
// markers are consistent — with the shank turned, and the summary's verdict names it.
TEST(Process, TrackedButImplausibleSaysSo) {
  const std::string d = (fs::temp_directory_path() / "myolive_implausible").string();
  fs::remove_all(d);
  ASSERT_EQ(RunCli("synth --motion gait --duration 4 --seed 8 --protocol plug_in_gait_lower_body --out " + d), 0);
  biomech::Model subject = TruthModel(d, "plug_in_gait_lower_body");
  const int shank = subject.FindBody("shank_r").value;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(80 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto& mk : subject.markers)
    if (mk.body == shank) mk.p_BM = turn * mk.p_BM;
  v1::Subject record = pipeline::SubjectFromModel(subject, "turned", 70);
  std::string json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(record, &json).ok());
  std::ofstream(d + "/turned.json") << json;
  std::string log;
  ASSERT_EQ(RunCli("process --markers " + d + "/markers.trc --forces " + d + "/forces.mot --subject " + d +
                       "/turned.json --protocol plug_in_gait_lower_body --out " + d + "/out",
                   &log),
            0)
      << log;
  v1::ProcessSummary s;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(ReadAll(d + "/out/summary.json"), &s).ok());
  EXPECT_EQ(s.tracked_frames(), s.frames());
  EXPECT_NE(s.plausibility().find("right shank axially rotated"), std::string::npos) << s.plausibility();
  EXPECT_NE(log.find("WARNING: implausible results"), std::string::npos) << log;
  ASSERT_EQ(s.mean_axial_rotation_deg_size(), 4);
  EXPECT_LT(s.mean_axial_rotation_deg(1), -60);  // the shank turned outwards by the markers' 80°
}

// A static trial in which a segment's landmark is never seen refuses to calibrate, naming the
// segment and its markers.
TEST(Process, StaticThatCannotCalibrateASegmentSaysWhich) {
  const std::string d = (fs::temp_directory_path() / "myolive_uncalibrated").string();
  fs::remove_all(d);
  ASSERT_EQ(RunCli("synth --motion squat --duration 1 --seed 4 --protocol plug_in_gait_lower_body --out " + d), 0);
  files::MarkerTable st = files::ReadTrcFile(d + "/static.trc");
  const int c = static_cast<int>(std::find(st.names.begin(), st.names.end(), "RANK") - st.names.begin());
  ASSERT_LT(c, st.num_markers());
  st.xyz.middleCols<3>(3 * c).setConstant(NAN);
  files::WriteTrcFile(d + "/static_no_rank.trc", st);
  std::string log;
  EXPECT_EQ(RunCli("process --markers " + d + "/markers.trc --static " + d +
                       "/static_no_rank.trc --protocol plug_in_gait_lower_body --out " + d + "/out",
                   &log),
            1)
      << log;
  EXPECT_NE(log.find("segment shank_r cannot be calibrated"), std::string::npos) << log;
  EXPECT_NE(log.find("RANK"), std::string::npos) << log;
}

// OpenSim's per-foot ground reactions (with and without an ExternalLoads file naming the feet)
// give the torques of the same loads in plate form.
TEST(Process, OpenSimPerFootLoadsGiveThePlatesTorques) {
  const std::string d = (fs::temp_directory_path() / "myolive_per_foot").string();
  fs::remove_all(d);
  ASSERT_EQ(RunCli("synth --motion gait --duration 3 --seed 2 --plate-noise 0 --out " + d), 0);
  std::ofstream(d + "/loads.xml")
      << "<?xml version=\"1.0\"?>\n<OpenSimDocument><ExternalLoads name=\"x\"><objects>\n"
         "<ExternalForce name=\"R\"><applied_to_body>calcn_r</applied_to_body><force_expressed_in_body>ground"
         "</force_expressed_in_body><point_expressed_in_body>ground</point_expressed_in_body>"
         "<force_identifier>ground_force_r_v</force_identifier><point_identifier>ground_force_r_p</point_identifier>"
         "<torque_identifier>ground_torque_r_</torque_identifier></ExternalForce>\n"
         "<ExternalForce name=\"L\"><applied_to_body>calcn_l</applied_to_body>"
         "<force_identifier>ground_force_l_v</force_identifier><point_identifier>ground_force_l_p</point_identifier>"
         "<torque_identifier>ground_torque_l_</torque_identifier></ExternalForce>\n"
         "</objects></ExternalLoads></OpenSimDocument>\n";
  std::string log;
  ASSERT_EQ(RunCli("process --markers " + d + "/markers.trc --forces " + d + "/forces.mot --out " + d + "/plates", &log), 0) << log;
  ASSERT_EQ(RunCli("process --markers " + d + "/markers.trc --forces " + d + "/forces_per_foot.mot --out " + d + "/feet", &log), 0) << log;
  EXPECT_NE(log.find("ground_force_r_v on foot_r"), std::string::npos) << log;
  ASSERT_EQ(RunCli("process --markers " + d + "/markers.trc --forces " + d + "/forces_per_foot.mot --external-loads " + d +
                    "/loads.xml --out " + d + "/xml",
                &log),
            0)
      << log;
  const files::TimeSeries plates = files::ReadStorageFile(d + "/plates/torques.sto");
  for (const char* run : {"feet", "xml"}) {
    const files::TimeSeries t = files::ReadStorageFile(d + "/" + run + "/torques.sto");
    ASSERT_EQ(t.num_rows(), plates.num_rows());
    const double diff = (t.data - plates.data).cwiseAbs().maxCoeff(), scale = plates.data.cwiseAbs().maxCoeff();
    std::printf("%s: per-foot loads against plates, worst torque difference %.2g N*m of %.0f\n", run, diff, scale);
    EXPECT_LT(diff, 1e-5 * scale) << run;
  }
  // An ExternalLoads file naming columns the forces file lacks fails, naming them.
  std::ofstream(d + "/bad.xml") << "<OpenSimDocument><ExternalLoads><objects><ExternalForce name=\"R\">"
                                   "<applied_to_body>calcn_r</applied_to_body><force_identifier>nope_v"
                                   "</force_identifier></ExternalForce></objects></ExternalLoads></OpenSimDocument>";
  EXPECT_EQ(RunCli("process --markers " + d + "/markers.trc --forces " + d + "/forces_per_foot.mot --external-loads " + d +
                    "/bad.xml --out " + d + "/bad",
                &log),
            1);
  EXPECT_NE(log.find("nope_v"), std::string::npos) << log;
}

// `compare --json` rows by variable.
std::map<std::string, std::map<std::string, double>> CompareRows(const std::string& args) {
  std::string out;
  EXPECT_EQ(RunCli("compare --json " + args, &out), 0) << out;
  std::map<std::string, std::map<std::string, double>> rows;
  for (size_t at = out.find("{\"variable\":\""); at != std::string::npos; at = out.find("{\"variable\":\"", at + 1)) {
    const size_t name_end = out.find('"', at + 13);
    const std::string name = out.substr(at + 13, name_end - at - 13);
    const std::string body = out.substr(at, out.find('}', at) - at);
    for (const char* key : {"r", "rms", "offset", "peak_ours", "peak_reference"}) {
      const size_t k = body.find(std::string("\"") + key + "\":");
      if (k != std::string::npos) rows[name][key] = std::atof(body.c_str() + k + std::strlen(key) + 3);
    }
  }
  return rows;
}

// The Plug-in Gait trial in shared data against its own Plug-in Gait outputs (the issue's
// acceptance list), and the thighs and shanks near neutral axially.
TEST(RealData, PlugInGaitTrialAgreesWithItsOwnPlugInGait) {
  MYOLIVE_REQUIRE_SHARED_DATA(dir, "c3d/btk");
  const std::string out = (fs::temp_directory_path() / "myolive_pig_compare").string();
  fs::remove_all(out);
  std::string log;
  ASSERT_EQ(RunCli("process --markers " + dir + "/PiG_Motion3_FF.c3d --static " + dir +
                    "/PiG_Calibration3_FF.c3d --protocol plug_in_gait_lower_body --out " + out,
                &log),
            0)
      << log;
  v1::ProcessSummary s;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(ReadAll(out + "/summary.json"), &s).ok());
  EXPECT_EQ(s.tracked_frames(), 293u);
  ASSERT_EQ(s.mean_axial_rotation_deg_size(), 4);
  for (int i = 0; i < 4; ++i) EXPECT_LT(std::abs(s.mean_axial_rotation_deg(i)), 15) << i;
  EXPECT_EQ(s.plausibility(), "plausible");
  EXPECT_DOUBLE_EQ(s.body_mass(), 74);
  auto rows = CompareRows("--stance --ours " + out + " --reference " + dir + "/PiG_Motion3_FF.c3d");
  for (const char* side : {"R", "L"}) {
    const std::string S = side;
    for (const char* j : {"Hip", "Knee", "Ankle"}) {
      const auto& a = rows[S + j + "Angles_X"];
      EXPECT_GE(a.at("r"), 0.98) << S << j;
      EXPECT_LE(a.at("rms"), 4.0) << S << j;
      const auto& m = rows[S + j + "Moment_X"];
      EXPECT_GE(m.at("r"), 0.95) << S << j << " moment";
      EXPECT_LE(m.at("rms"), 0.12) << S << j << " moment";
    }
    EXPECT_GE(rows[S + "HipAngles_Y"].at("r"), 0.9) << S;
    for (const char* c : {"_X", "_Y", "_Z"}) EXPECT_GE(rows[S + "PelvisAngles" + c].at("r"), 0.9) << S << c;
    const auto& ankle = rows[S + "AnkleMoment_X"];
    EXPECT_NEAR(ankle.at("peak_ours") / ankle.at("peak_reference"), 1, 0.1) << S;
  }
}

// The same trial unlabeled (names dropped, points shuffled every frame): it starts mid-walk, so
// only labeling from any pose, with the static's calibration, can begin it — from its first
// frame, its labels the file's on ≥ 99.9 % of the marker-frames, none wrong; the moments as
// labeled.
TEST(RealData, PlugInGaitTrialUnlabeledIsLabeledFromAnyPose) {
  MYOLIVE_REQUIRE_SHARED_DATA(dir, "c3d/btk");
  const std::string out = (fs::temp_directory_path() / "myolive_pig_unlabeled").string();
  fs::remove_all(out);
  std::string log;
  ASSERT_EQ(RunCli("process --markers " + dir + "/PiG_Motion3_FF.c3d --unlabeled --static " + dir +
                    "/PiG_Calibration3_FF.c3d --protocol plug_in_gait_lower_body --out " + out,
                &log),
            0)
      << log;
  v1::ProcessSummary s;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(ReadAll(out + "/summary.json"), &s).ok());
  const v1::LabelCheck& c = s.label_check();
  std::printf("unlabeled: %u of %u frames tracked from %.2f s (first tracked %.2f s); labels %lu of %lu as the "
              "file's, %lu wrong, %lu unlabeled\n", s.tracked_frames(), s.frames(), c.first_tracked_time(),
              s.first_tracked_time(), c.agreeing(), c.marker_frames(), c.wrong(), c.unlabeled());
  EXPECT_EQ(s.tracked_frames(), 293u);
  EXPECT_GT(c.marker_frames(), 4000u);
  EXPECT_GE(c.agreeing(), 0.999 * c.marker_frames());
  EXPECT_EQ(c.wrong(), 0u);
  auto rows = CompareRows("--stance --ours " + out + " --reference " + dir + "/PiG_Motion3_FF.c3d");
  for (const char* side : {"R", "L"})
    for (const char* j : {"Hip", "Knee", "Ankle"}) EXPECT_GE(rows[std::string(side) + j + "Moment_X"].at("r"), 0.95);
}

}  // namespace
}  // namespace myolive

namespace myolive {
namespace {

// c3d.org's gait-pig.c3d: no static, no measurements, no body mass, SACR instead of the PSIS and
// no heel markers. Calibrated on the walk (the wands place the knee and ankle centres, Plug-in
// Gait's convention), the mass estimated from the plates and said so. The ankle is not asserted:
// without the lab's static its foot offset is unknown (README: about −11°).
TEST(RealData, GaitPigCalibratedOnTheWalk) {
  MYOLIVE_REQUIRE_SHARED_DATA(file, "c3d/c3d.org/sample_03/gait-pig.c3d");
  const std::string out = (fs::temp_directory_path() / "myolive_gait_pig").string();
  fs::remove_all(out);
  std::string log;
  ASSERT_EQ(RunCli("process --markers " + file + " --protocol plug_in_gait_lower_body --out " + out, &log), 0) << log;
  EXPECT_NE(log.find("estimated from the plates"), std::string::npos) << log;
  v1::ProcessSummary s;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(ReadAll(out + "/summary.json"), &s).ok());
  EXPECT_EQ(s.tracked_frames(), s.frames());
  EXPECT_NE(s.body_mass_source().find("force plates"), std::string::npos);
  auto rows = CompareRows("--stance --ours " + out + " --reference " + file);
  for (const char* side : {"R", "L"}) {
    const std::string S = side;
    for (const char* j : {"Hip", "Knee"}) {
      EXPECT_GE(rows[S + j + "Angles_X"].at("r"), 0.98) << S << j;
      EXPECT_LE(rows[S + j + "Angles_X"].at("rms"), 4.0) << S << j;
    }
    for (const char* j : {"Hip", "Knee", "Ankle"}) EXPECT_GE(rows[S + j + "Moment_X"].at("r"), 0.95) << S << j;
    for (const char* c : {"_X", "_Y", "_Z"}) EXPECT_GE(rows[S + "PelvisAngles" + c].at("r"), 0.9) << S << c;
  }
}

}  // namespace
}  // namespace myolive
