// C3D recordings in lab terms, on BTK's Plug-in Gait trial: the plates' reactions on the subject
// against the ground reactions Plug-in Gait stored in the same file (an independent
// computation: Vicon's), and the labeled pipeline on its calibration and walking trials.
#include "drivers/replay/c3d_trial.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "server/models/model_loader.h"
#include "server/pipeline/tracker.h"
#include "tests/shared_data.h"

namespace myolive::replay {
namespace {

TEST(C3dTrial, PlatesMatchPlugInGaitsGroundReactions) {
  MYOLIVE_REQUIRE_SHARED_DATA(path, "c3d/btk/PiG_Motion3_FF.c3d");
  const files::C3dFile f = files::ReadC3dFile(path);
  const C3dTrial t = ToTrial(f);
  ASSERT_EQ(t.plates.size(), 3u);
  // Plug-in Gait's per-foot reaction, normalised by the body mass (PROCESSING:BODYMASS, 74 kg).
  const double mass = f.Find("PROCESSING", "BODYMASS")->numbers.at(0);
  const double weight = mass * 9.81;
  std::vector<double> d;
  for (const char* foot : {"LGroundReactionForce", "RGroundReactionForce"}) {
    const int p = f.Point(foot);
    ASSERT_GE(p, 0) << foot;
    for (int fr = 0; fr < f.num_frames(); ++fr) {
      const Eigen::Vector3d pig = f.points.block<1, 3>(fr, 3 * p).transpose() * mass;
      if (!pig.allFinite() || pig.z() < 50) continue;
      double best = INFINITY;
      for (const biomech::PlateSample& s : t.samples[fr]) best = std::min(best, (s.f_W - pig).norm());
      d.push_back(best);
    }
  }
  std::sort(d.begin(), d.end());
  ASSERT_GT(d.size(), 150u);
  const double median = d[d.size() / 2];
  std::printf("PiG_Motion3_FF: %zu foot samples, |plate − Plug-in Gait| median %.1f N, worst %.1f N "
              "(%.2f %% BW)\n", d.size(), median, d.back(), 100 * d.back() / weight);
  // We take the analog sample at the frame's time; Vicon's frame value differs by up to a few
  // newtons of the 1 kHz signal's change within the 10 ms frame (measured: 15 N at a heel strike).
  EXPECT_LT(median, 0.005 * weight);
  EXPECT_LT(d.back(), 0.03 * weight);
  // Every plate lies on the floor (z = 0) facing up, its transducer origin below the surface.
  for (const biomech::ForcePlate& p : t.plates) {
    const biomech::PlateFrame frame = biomech::CalcPlateFrame(p);
    EXPECT_GT(frame.R_WP(2, 2), 0.999);
    EXPECT_NEAR(frame.center_W.z(), 0, 0.005);
    EXPECT_LT(p.origin.z(), -0.03);
  }
}

// The centre of pressure from the standard formulas, with our signs, stays on the plate under
// load in real files (with a wrong sign of a moment or of the origin's offset it runs off it).
TEST(C3dTrial, CentresOfPressureOfRealFilesLieOnTheirPlates) {
  MYOLIVE_REQUIRE_SHARED_DATA(root, "c3d");
  for (const char* name : {"c3d.org/sample_10/TYPE-2.C3D", "c3d.org/sample_10/TYPE-4.C3D",
                           "c3d.org/sample_10/TYPE-3.c3d", "btk/PiG_Motion3_FF.c3d"}) {
    SCOPED_TRACE(name);
    const files::C3dFile f = files::ReadC3dFile(root + "/" + name);
    int loaded = 0;
    double worst = 0;  // how far outside its plate a centre of pressure came, m
    for (int p = 0; p < static_cast<int>(f.plates.size()); ++p) {
      const biomech::ForcePlate plate = PlateGeometry(f, p);
      const biomech::PlateFrame frame = biomech::CalcPlateFrame(plate);
      const Eigen::Vector3d half = 0.5 * (frame.R_WP.transpose() * (plate.corners[0] - plate.corners[2])).cwiseAbs();
      for (int s = 0; s < f.analog.rows(); ++s) {
        const biomech::PlateReading r = biomech::CalcPlateReading(plate, PlateSampleAt(f, p, s), 100);
        if (!r.loaded) continue;
        ++loaded;
        const Eigen::Vector3d local = frame.R_WP.transpose() * (r.cop_W - frame.center_W);
        worst = std::max({worst, std::abs(local.x()) - half.x(), std::abs(local.y()) - half.y()});
      }
    }
    std::printf("%s: %d loaded samples, centre of pressure at most %.1f mm outside its plate\n", name,
                loaded, 1e3 * std::max(worst, 0.0));
    EXPECT_GT(loaded, 100);
    EXPECT_LT(worst, 0.01);
  }
}

TEST(C3dTrial, LabeledCalibrationAndWalkingTrack) {
  MYOLIVE_REQUIRE_SHARED_DATA(dir, "c3d/btk");
  const biomech::Model reference =
      models::BuildModel(models::DefaultModelSpec(), "plug_in_gait_lower_body");
  auto frames = [&](const C3dTrial& t, int fr) {
    Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Constant(3, reference.num_markers(), NAN);
    for (int i = 0; i < reference.num_markers(); ++i)
      for (int c = 0; c < t.markers.num_markers(); ++c)
        if (t.markers.names[c] == reference.markers[i].name)
          pts.col(i) = t.markers.xyz.row(fr).segment<3>(3 * c).transpose();
    return pts;
  };
  const C3dTrial st = ToTrial(files::ReadC3dFile(dir + "/PiG_Calibration3_FF.c3d"));
  pipeline::TrackerOptions opt;
  opt.subject_mass = 74;
  pipeline::Tracker calib(reference, opt);
  bool scaled = false;
  for (int fr = 0; fr < st.markers.num_frames() && !scaled; ++fr)
    scaled = calib.Step(st.markers.time[fr], frames(st, fr), true, {}).initialized;
  ASSERT_TRUE(scaled);
  // The wand markers (THI, TIB) sit centimetres from the protocol's nominal places: left out of
  // the fit, the others fit within millimetres.
  std::printf("calibration: scaling rms %.1f mm, worst %.1f mm\n", calib.last_scaling().rms * 1e3,
              calib.last_scaling().worst_marker * 1e3);
  EXPECT_LT(calib.last_scaling().rms, 0.008);
  const C3dTrial walk = ToTrial(files::ReadC3dFile(dir + "/PiG_Motion3_FF.c3d"));
  biomech::Model subject = calib.model();
  subject.force_plates = walk.plates;
  biomech::Model ref = reference;
  ref.force_plates = walk.plates;
  pipeline::Tracker tracker(ref, opt, &subject);
  int tracked = 0;
  double peak_vertical = 0;
  for (int fr = 0; fr < walk.markers.num_frames(); ++fr) {
    const pipeline::TrackResult& r = tracker.Step(walk.markers.time[fr], frames(walk, fr), true, walk.samples[fr]);
    tracked += r.tracked;
    for (const auto& s : walk.samples[fr]) peak_vertical = std::max(peak_vertical, s.f_W.z());
  }
  std::printf("walk: %d of %d frames tracked; peak plate load %.2f BW\n", tracked,
              walk.markers.num_frames(), peak_vertical / (74 * 9.81));
  EXPECT_EQ(tracked, walk.markers.num_frames());
}

}  // namespace
}  // namespace myolive::replay
