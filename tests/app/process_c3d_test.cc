// CLI contract on real data: `myolive process` straight from BTK's Plug-in Gait C3D, its plates
// from the file and its calibration trial as --static.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formats/opensim_files.h"
#include "tests/shared_data.h"

namespace myolive {
namespace {

namespace fs = std::filesystem;

TEST(ProcessC3d, PlugInGaitTrialWithItsCalibrationAndPlates) {
  MYOLIVE_REQUIRE_SHARED_DATA(dir, "c3d/btk");
  const fs::path out = fs::temp_directory_path() / "myolive_process_pig";
  fs::remove_all(out);
  const std::string cmd = std::string(MYOLIVE_BIN) + " process --markers " + dir + "/PiG_Motion3_FF.c3d --static " +
                          dir + "/PiG_Calibration3_FF.c3d --protocol plug_in_gait_lower_body --mass 74 --out " +
                          out.string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out / "summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string summary = ss.str();
  EXPECT_NE(summary.find("\"frames\": 293"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"tracked_frames\": 293"), std::string::npos) << summary;
  // The plates came from the file: the feet carry about body weight in stance.
  const files::TimeSeries grf = files::ReadStorageFile((out / "grf.sto").string());
  double peak = 0;
  for (const char* foot : {"foot_r_force_z", "foot_l_force_z"})
    peak = std::max(peak, grf.data.col(grf.Column(foot)).maxCoeff());
  std::printf("process PiG_Motion3_FF.c3d: peak vertical reaction %.2f BW\n", peak / (74 * 9.81));
  EXPECT_GT(peak, 0.9 * 74 * 9.81);
  EXPECT_LT(peak, 1.5 * 74 * 9.81);
  EXPECT_TRUE(fs::exists(out / "torques.sto"));
  EXPECT_TRUE(fs::exists(out / "muscles.sto"));
}

// `synth` writes the take as markers.c3d too (markers and plates): `process` on it gives what it
// gives on markers.trc + forces.mot, to float precision.
TEST(ProcessC3d, ASynthesizedC3dEqualsItsTrcAndMot) {
  const fs::path dir = fs::temp_directory_path() / "myolive_synth_c3d";
  fs::remove_all(dir);
  const std::string bin = MYOLIVE_BIN, d = dir.string();
  auto run = [&](const std::string& args) { return std::system((bin + " " + args + " > /dev/null 2>&1").c_str()); };
  ASSERT_EQ(run("synth --motion gait --duration 3 --seed 3 --out " + d), 0);
  ASSERT_EQ(run("process --markers " + d + "/markers.trc --forces " + d + "/forces.mot --out " + d + "/trc"), 0);
  ASSERT_EQ(run("process --markers " + d + "/markers.c3d --out " + d + "/c3d"), 0);
  for (const char* f : {"torques.sto", "grf.sto"}) {
    const files::TimeSeries a = files::ReadStorageFile(d + "/trc/" + f), b = files::ReadStorageFile(d + "/c3d/" + f);
    ASSERT_EQ(a.labels, b.labels) << f;
    ASSERT_EQ(a.num_rows(), b.num_rows()) << f;
    const double diff = (a.data - b.data).cwiseAbs().maxCoeff(), scale = a.data.cwiseAbs().maxCoeff();
    std::printf("%s: TRC+MOT vs C3D, worst difference %.2g of %.0f\n", f, diff, scale);
    EXPECT_LT(diff, 1e-4 * scale) << f;  // C3D stores float32 millimetres
  }
}

}  // namespace
}  // namespace myolive
