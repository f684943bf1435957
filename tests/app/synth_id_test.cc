// CLI contract: `myolive synth` then `myolive id` on its truth kinematics and plate data gives
// back the true joint torques (noise-free plates) or torques with a noise-level residual.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formats/opensim_files.h"

namespace myolive {
namespace {

namespace fs = std::filesystem;

std::string RunCli(const std::string& args) {
  const std::string cmd = std::string(MYOLIVE_BIN) + " " + args + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return rc == 0 ? "" : "command failed (" + std::to_string(rc) + "): " + cmd;
}

struct Result {
  files::TimeSeries truth, torques;
};

Result SynthAndId(const std::string& motion, double duration, bool noise) {
  const fs::path dir = fs::temp_directory_path() / ("myolive_id_" + motion + (noise ? "_n" : ""));
  fs::remove_all(dir);
  const std::string out = dir.string();
  EXPECT_EQ(RunCli("synth --motion " + motion + " --duration " + std::to_string(duration) +
                " --seed 7 --out " + out + (noise ? "" : " --no-noise")),
            "");
  EXPECT_EQ(RunCli("id --kinematics " + out + "/truth.sto --forces " + out + "/forces.mot --subject " +
                out + "/subject.json --out " + out),
            "");
  return {files::ReadStorageFile(out + "/truth.sto"), files::ReadStorageFile(out + "/torques.sto")};
}

// The truth's torques come from the same SolveInverseDynamics (checked against Simbody and the
// explicit equations of motion in tests/biomech/): this checks what `synth` and `id` add around
// it — the files written and read back, the plates' loads assigned to the feet through their
// centres of pressure, the subject's scaling — not the dynamics.
TEST(SynthId, IdOnTheWrittenFilesReproducesTheVirtualLabsTorquesWhereThePlatesMeasure) {
  for (const char* motion : {"squat", "jump", "gait"}) {
    const Result r = SynthAndId(motion, std::string(motion) == "gait" ? 16 : 6, false);
    ASSERT_EQ(r.truth.num_rows(), r.torques.num_rows());
    double worst_residual = 0, worst_torque = 0;
    int frames = 0;
    const int plate_r = r.truth.Column("foot_r_plate"), plate_l = r.truth.Column("foot_l_plate");
    const int fz_r = r.truth.Column("foot_r_force_z"), fz_l = r.truth.Column("foot_l_force_z");
    for (int f = 0; f < r.truth.num_rows(); ++f) {
      // Frames where every loaded foot stands on a plate (the gait also steps on the floor).
      const bool measured = (r.truth.data(f, fz_r) == 0 || r.truth.data(f, plate_r) > 0) &&
                            (r.truth.data(f, fz_l) == 0 || r.truth.data(f, plate_l) > 0);
      if (!measured) continue;
      ++frames;
      for (const auto& label : r.torques.labels) {
        const double ours = r.torques.data(f, r.torques.Column(label));
        const double truth = r.truth.data(f, r.truth.Column(label));
        if (label.find("residual") != std::string::npos)
          worst_residual = std::max(worst_residual, std::abs(ours));
        else
          worst_torque = std::max(worst_torque, std::abs(ours - truth));
      }
    }
    EXPECT_GT(frames, std::string(motion) == "gait" ? 150 : 550) << motion;
    EXPECT_LT(worst_residual, 1e-6) << motion;
    EXPECT_LT(worst_torque, 1e-6) << motion;
  }
}

TEST(SynthId, PlateNoiseGivesANoiseLevelResidual) {
  const Result r = SynthAndId("squat", 10, true);
  double sum_f = 0, sum_m = 0;
  for (int f = 0; f < r.torques.num_rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      sum_f += std::pow(r.torques.data(f, r.torques.Column(std::string("pelvis_residual_f") + "xyz"[c])), 2);
      sum_m += std::pow(r.torques.data(f, r.torques.Column(std::string("pelvis_residual_m") + "xyz"[c])), 2);
    }
  const double rms_f = std::sqrt(sum_f / (3 * r.torques.num_rows()));
  const double rms_m = std::sqrt(sum_m / (3 * r.torques.num_rows()));
  // Two plates with σ = 0.3 N per component: the residual force is √2 · 0.3 ≈ 0.42 N; the
  // moment adds the force noise times the lever from the plates to the pelvis (≈ 1 m).
  EXPECT_NEAR(rms_f, 0.42, 0.06);
  EXPECT_GT(rms_m, 0.3);
  EXPECT_LT(rms_m, 1.5);
  RecordProperty("residual_force_rms", std::to_string(rms_f));
  RecordProperty("residual_moment_rms", std::to_string(rms_m));
}

TEST(SynthId, BadInputFailsCleanly) {
  EXPECT_NE(RunCli("synth --motion dance --duration 1 --out /tmp/x"), "");
  EXPECT_NE(RunCli("id --kinematics /nonexistent.sto --out /tmp/x"), "");
  EXPECT_NE(RunCli("synth --motion squat --duration abc --out /tmp/x"), "");
}

}  // namespace
}  // namespace myolive

namespace myolive {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(Process, UnlabeledVirtualLabTakeEndToEnd) {
  const fs::path dir = fs::temp_directory_path() / "myolive_process";
  fs::remove_all(dir);
  const std::string d = dir.string();
  ASSERT_EQ(RunCli("synth --motion gait --duration 8 --seed 2 --ghosts 3 --occlusion 0.05 "
                   "--unlabeled --out " + d),
            "");
  ASSERT_EQ(RunCli("process --markers " + d + "/markers.trc --forces " + d +
                   "/forces.mot --unlabeled --mass 70 --out " + d + "/out"),
            "");
  for (const char* f : {"kinematics.mot", "torques.sto", "grf.sto", "muscles.sto", "reactions.sto",
                        "summary.json"})
    EXPECT_TRUE(fs::exists(d + "/out/" + f)) << f;
  // Activations in [0, 1] for the 86 muscles; reactions also per body weight.
  const files::TimeSeries act = files::ReadStorageFile(d + "/out/muscles.sto");
  ASSERT_EQ(act.labels.size(), 86u);
  EXPECT_EQ(act.num_rows(), 801);
  EXPECT_GE(act.data.minCoeff(), 0.0);
  EXPECT_LE(act.data.maxCoeff(), 1.0);
  const files::TimeSeries jr = files::ReadStorageFile(d + "/out/reactions.sto");
  EXPECT_GE(jr.Column("knee_r_on_shank_r_fz_bw"), 0);
  const std::string summary = ReadAll(d + "/out/summary.json");
  EXPECT_NE(summary.find("\"frames\": 801"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"tracked_frames\": 801"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"reboots\": 0"), std::string::npos) << summary;
  // The kinematics file is the `id` input format: the pipeline's torques can be recomputed.
  const files::TimeSeries k = files::ReadStorageFile(d + "/out/kinematics.mot");
  EXPECT_EQ(k.num_rows(), 801);
  EXPECT_GE(k.Column("knee_r_y"), -1);
  // Bad input: a TRC that does not exist, names matching no protocol marker.
  EXPECT_NE(RunCli("process --markers /nonexistent.trc --out " + d), "");
  EXPECT_NE(RunCli("process --markers " + d + "/markers.trc --out " + d + "/x"), "");
}

// `process --filter ekf-d` on a virtual jump (labeled markers with the paper's noise, the
// plates, the subject's model): the EKF-D's sagittal hip, knee and ankle torques are closer to
// the truth than the EKF-K's with inverse dynamics on the same recording.
// `process` with the EKF-K and with the EKF-D on a synthesized take: the sagittal hip, knee and
// ankle torques' RMS against the truth (N·m, from 0.5 s), and the EKF-D's summary.
void ProcessBothFilters(const std::string& motion, double duration, int seed, double rms[2], std::string* summary) {
  const fs::path dir = fs::temp_directory_path() / ("myolive_process_ekfd_" + motion);
  fs::remove_all(dir);
  const std::string d = dir.string();
  ASSERT_EQ(RunCli("synth --motion " + motion + " --duration " + std::to_string(duration) + " --seed " +
                   std::to_string(seed) + " --out " + d),
            "");
  const files::TimeSeries truth = files::ReadStorageFile(d + "/truth.sto");
  for (int k = 0; k < 2; ++k) {
    const std::string filter = k == 0 ? "ekf-k" : "ekf-d", out = d + "/" + filter;
    ASSERT_EQ(RunCli("process --markers " + d + "/markers.trc --forces " + d + "/forces.mot --subject " + d +
                     "/subject.json --filter " + filter + " --out " + out),
              "");
    const files::TimeSeries tq = files::ReadStorageFile(out + "/torques.sto");
    double sum = 0;
    int n = 0;
    for (int f = 0; f < tq.num_rows(); ++f) {
      if (tq.time[f] < 0.5) continue;
      int row = 0;
      while (row + 1 < truth.num_rows() && truth.time[row] < tq.time[f] - 1e-9) ++row;
      for (const char* c : {"hip_r_y", "hip_l_y", "knee_r_y", "knee_l_y", "ankle_r_y", "ankle_l_y"}) {
        const double e = tq.data(f, tq.Column(c)) - truth.data(row, truth.Column(c));
        sum += e * e, ++n;
      }
    }
    ASSERT_GT(n, 6 * 300) << filter;
    rms[k] = std::sqrt(sum / n);
    if (k == 1) *summary = ReadAll(out + "/summary.json");
  }
}

TEST(Process, EkfDOnAVirtualJump) {
  double rms[2];
  std::string summary;
  ProcessBothFilters("jump", 4, 3, rms, &summary);
  EXPECT_NE(summary.find("\"filter\": \"ekf-d\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"ekf_d_starts\": 1"), std::string::npos) << summary;
  std::printf("virtual jump, sagittal torques RMS vs truth: EKF-K + ID %.1f N·m, EKF-D %.1f N·m\n", rms[0], rms[1]);
  EXPECT_LT(rms[1], 0.7 * rms[0]);
  const std::string d = (fs::temp_directory_path() / "myolive_process_ekfd_jump").string();
  EXPECT_NE(RunCli("process --markers " + d + "/markers.trc --filter ekf-d --out " + d + "/x"), "");  // no plates
}

// Through a whole walking take (standing, the pass over the two plates, the turn): most steps
// land beside the plates, their reactions estimated (GroundSupport); the EKF-D starts once and
// keeps the estimate to the end.
TEST(Process, EkfDThroughAVirtualGait) {
  double rms[2];
  std::string summary;
  ProcessBothFilters("gait", 12, 4, rms, &summary);
  EXPECT_NE(summary.find("\"ekf_d_starts\": 1"), std::string::npos) << summary;
  std::printf("virtual gait (plates only), sagittal torques RMS vs truth: EKF-K + ID %.1f N·m, EKF-D %.1f N·m\n", rms[0],
              rms[1]);
  EXPECT_LT(rms[1], 0.85 * rms[0]);
}

TEST(Bench, JsonHasEveryStage) {
  const std::string out = (fs::temp_directory_path() / "myolive_bench.json").string();
  ASSERT_EQ(RunCli("bench --json --duration 3 > " + out), "");
  const std::string json = ReadAll(out);
  for (const char* k : {"\"label\"", "\"ekf_k\"", "\"id\"", "\"muscles\"", "\"pipeline\"", "\"median_us\"", "\"p99_us\""})
    EXPECT_NE(json.find(k), std::string::npos) << k << " in " << json;
}

}  // namespace
}  // namespace myolive

#include "tests/shared_data.h"

namespace myolive {
namespace {

// Real data: OpenSim's Rajagopal walking example, labeled, scaled on its static trial.
TEST(RealData, RajagopalWalkLabeledWithStatic) {
  MYOLIVE_REQUIRE_SHARED_DATA(walk, "opensim/rajagopal/motion_capture_walk.trc");
  MYOLIVE_REQUIRE_SHARED_DATA(still, "opensim/rajagopal/static_walk_1.trc");
  const std::string d = (fs::temp_directory_path() / "myolive_rajagopal").string();
  fs::remove_all(d);
  ASSERT_EQ(RunCli("process --markers " + walk + " --static " + still +
                   " --protocol rajagopal_walk --mass 72 --out " + d),
            "");
  const std::string summary = ReadAll(d + "/summary.json");
  EXPECT_NE(summary.find("\"tracked_frames\": 238"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"reboots\": 0"), std::string::npos) << summary;
  const auto pos = summary.find("\"marker_residual_rms\": ");
  ASSERT_NE(pos, std::string::npos);
  EXPECT_LT(std::stod(summary.substr(pos + 23)), 0.03) << summary;
}

}  // namespace
}  // namespace myolive

namespace myolive {
namespace {

TEST(SynthPendulum, WritesTheDoublePendulumWithItsTruth) {
  const std::string d = (fs::temp_directory_path() / "myolive_pendulum").string();
  fs::remove_all(d);
  ASSERT_EQ(RunCli("synth --motion pendulum --duration 4 --seed 3 --out " + d), "");
  const files::TimeSeries truth = files::ReadStorageFile(d + "/truth.sto");
  const files::MarkerTable m = files::ReadTrcFile(d + "/markers.trc");
  const files::TimeSeries f = files::ReadStorageFile(d + "/forces.mot");
  ASSERT_EQ(truth.num_rows(), 401);
  EXPECT_EQ(m.num_markers(), 4);
  // Table 1: Θ = 0.9 rad, ω = π; the plate's vertical force averages the weight (75 kg).
  double max_theta = 0, mean_fz = 0;
  for (int r = 0; r < truth.num_rows(); ++r) {
    max_theta = std::max(max_theta, std::abs(truth.data(r, truth.Column("theta1"))));
    mean_fz += f.data(r, f.Column("plate1_ground_force_vy")) / f.num_rows();  // y up in the file
  }
  EXPECT_NEAR(max_theta, 0.9, 1e-3);
  EXPECT_NEAR(mean_fz, 75 * 9.81, 0.05 * 75 * 9.81);
}

}  // namespace
}  // namespace myolive

namespace myolive {
namespace {

// `bench pendulum --json`: the 24 rows of Table 3 with their keys, the recommended row within
// the paper's standard deviation on a few realisations; bad options refused.
TEST(BenchPendulum, JsonHasTable3sRows) {
  const std::string out = (fs::temp_directory_path() / "myolive_bench_pendulum.json").string();
  ASSERT_EQ(RunCli("bench pendulum --runs 5 --json > " + out), "");
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string json = ss.str();
  int rows = 0;
  for (size_t p = json.find("\"integrator\""); p != std::string::npos; p = json.find("\"integrator\"", p + 1)) ++rows;
  EXPECT_EQ(rows, 24);
  for (const char* key : {"\"phi\"", "\"q\"", "\"fk\"", "\"rms_mean\"", "\"rms_sd\"", "\"rt_ratio\"",
                          "\"rms_noise_free\"", "\"delay_ms\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  const std::string rec = "\"integrator\":\"heun\",\"phi\":\"2\",\"q\":\"1\",\"fk\":\"simplified\",\"rms_mean\":";
  const size_t p = json.find(rec);
  ASSERT_NE(p, std::string::npos);
  EXPECT_NEAR(std::stod(json.substr(p + rec.size())), 2.09, 0.39);
  EXPECT_NE(RunCli("bench pendulum --runs 0"), "");
  EXPECT_NE(RunCli("bench pendulum --density literal"), "");
}

}  // namespace
}  // namespace myolive

namespace myolive {
namespace {

// Every command parses its numbers with one checked parser: a value that is not a number, or
// out of range, is a usage error (exit 2) naming the option.
TEST(Cli, ABadNumberIsAUsageErrorNamingItsOption) {
  const std::pair<const char*, const char*> cases[] = {
      {"serve --demo --port x", "--port expects an integer, got 'x'"},
      {"serve --demo --port 70000", "--port takes 0 to 65535"},
      {"synth --motion squat --duration 1e999 --out /tmp/myolive_bad", "--duration expects a number"},
      {"synth --motion squat --seed -3 --out /tmp/myolive_bad", "--seed takes 0 to"},
      {"natnet-emulate --from /nonexistent --rate abc", "--rate expects a number, got 'abc'"},
  };
  const std::string log = (fs::temp_directory_path() / "myolive_bad_number.log").string();
  for (const auto& [args, message] : cases) {
    const int rc = std::system((std::string(MYOLIVE_BIN) + " " + args + " > " + log + " 2>&1").c_str());
    std::ifstream in(log);
    std::stringstream out;
    out << in.rdbuf();
    EXPECT_EQ(WEXITSTATUS(rc), 2) << args << ": " << out.str();
    EXPECT_NE(out.str().find(message), std::string::npos) << args << ": " << out.str();
  }
}

}  // namespace
}  // namespace myolive
