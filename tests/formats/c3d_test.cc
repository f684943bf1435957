// The C3D reader on c3d.org's sample suite and BTK's Plug-in Gait trial, and the writer by
// round trips in every processor format and storage kind.
#include "formats/c3d.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "tests/shared_data.h"

namespace myolive::files {
namespace {


TEST(C3d, ReadsEveryFileOfTheSampleSuite) {
  MYOLIVE_REQUIRE_SHARED_DATA(root, "c3d");
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    std::string ext = e.path().extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(c));
    if (ext != ".c3d") continue;
    SCOPED_TRACE(e.path().string());
    const C3dFile f = ReadC3dFile(e.path().string());
    EXPECT_GT(f.num_frames(), 0);
    EXPECT_GT(f.point_rate, 0);
    EXPECT_EQ(f.points.cols(), 3 * f.num_points());
    // Every valid value is finite and of a sane size (markers in mm; PiG moments in N·mm).
    for (long i = 0; i < f.points.size(); ++i)
      if (!std::isnan(f.points.data()[i])) { ASSERT_LT(std::abs(f.points.data()[i]), 1e7); }
    ASSERT_TRUE(f.analog.allFinite());
    ++files;
  }
  EXPECT_EQ(files, 16);
}

TEST(C3d, Sample10Type2AndType4GiveTheSameForces) {
  MYOLIVE_REQUIRE_SHARED_DATA(root, "c3d/c3d.org/sample_10");
  auto Sample = [&](const char* name) { return ReadC3dFile(root + "/" + name); };
  const C3dFile t2 = Sample("TYPE-2.C3D");
  const C3dFile t4 = Sample("TYPE-4.C3D");
  EXPECT_EQ(t2.processor, C3dProcessor::kDec);
  ASSERT_EQ(t2.plates.size(), t4.plates.size());
  ASSERT_GE(t2.plates.size(), 1u);
  EXPECT_EQ(t2.plates[0].type, 2);
  EXPECT_EQ(t4.plates[0].type, 4);
  ASSERT_EQ(t2.analog.rows(), t4.analog.rows());
  double peak = 0, worst_f = 0, worst_m = 0;
  for (size_t p = 0; p < t2.plates.size(); ++p)
    for (int s = 0; s < t2.analog.rows(); ++s) {
      const C3dWrench a = PlateWrench(t2, static_cast<int>(p), s);
      const C3dWrench b = PlateWrench(t4, static_cast<int>(p), s);
      peak = std::max(peak, -a.force.z());  // the reaction on the subject, plate z down
      worst_f = std::max(worst_f, (a.force - b.force).norm());
      worst_m = std::max(worst_m, (a.moment - b.moment).norm());
    }
  std::printf("sample_10: peak Fz %.1f N; TYPE-2 vs TYPE-4 worst |ΔF| %.2f N, |ΔM| %.3f N·m\n",
              peak, worst_f, worst_m);
  EXPECT_GT(peak, 300);
  // TYPE-2 uses the diagonal of the sensitivity matrix only: the cross-talk terms are a few
  // percent of the load.
  EXPECT_LT(worst_f, 0.05 * peak);
}

TEST(C3d, GaitRawAndGaitPigHoldTheSameMarkers) {
  MYOLIVE_REQUIRE_SHARED_DATA(root, "c3d/c3d.org/sample_03");
  const C3dFile raw = ReadC3dFile(root + "/gait-raw.c3d");
  const C3dFile pig = ReadC3dFile(root + "/gait-pig.c3d");
  ASSERT_EQ(raw.num_frames(), pig.num_frames());
  std::vector<double> d;
  Eigen::RowVector3d bias = Eigen::RowVector3d::Zero();
  for (int i = 0; i < raw.num_points(); ++i) {
    const int j = pig.Point(raw.point_labels[i]);  // "A22:LASI" in gait-pig
    if (j < 0) continue;
    for (int fr = 0; fr < raw.num_frames(); ++fr) {
      const auto a = raw.points.block<1, 3>(fr, 3 * i), b = pig.points.block<1, 3>(fr, 3 * j);
      if (!a.allFinite() || !b.allFinite()) continue;
      d.push_back((a - b).norm());
      bias += a - b;
    }
  }
  std::sort(d.begin(), d.end());
  ASSERT_GT(d.size(), 1000u);
  bias /= static_cast<double>(d.size());
  const double median = d[d.size() / 2], p95 = d[d.size() * 95 / 100];
  std::printf("gait-raw vs gait-pig: %zu marker samples, difference median %.2f, p95 %.2f, worst "
              "%.1f %s, mean (%.2f %.2f %.2f)\n", d.size(), median, p95, d.back(),
              raw.point_units.c_str(), bias.x(), bias.y(), bias.z());
  // The same trajectories; the processed file's are filtered (zero-mean differences of a few
  // mm, while one frame of offset would be 25 mm: measured).
  EXPECT_LT(median, 5);
  EXPECT_LT(p95, 10);
  EXPECT_LT(bias.norm(), 0.3);
}

TEST(C3d, PlugInGaitOutputsAndEventsAreReadable) {
  MYOLIVE_REQUIRE_SHARED_DATA(path, "c3d/btk/PiG_Motion3_FF.c3d");
  const C3dFile f = ReadC3dFile(path);
  EXPECT_EQ(f.processor, C3dProcessor::kIntel);
  const C3dParameter* angles = f.Find("point", "angles");
  ASSERT_NE(angles, nullptr);
  const int knee = f.Point("LKneeAnglesV");
  ASSERT_GE(knee, 0);
  double lo = INFINITY, hi = -INFINITY;
  for (int fr = 0; fr < f.num_frames(); ++fr) {
    const double flex = f.points(fr, 3 * knee);
    if (std::isnan(flex)) continue;
    lo = std::min(lo, flex), hi = std::max(hi, flex);
  }
  std::printf("PiG_Motion3_FF: %d frames at %.0f Hz, %d points, %d analog at %.0f Hz, %zu plates, "
              "%zu events; left knee flexion %.1f to %.1f deg\n",
              f.num_frames(), f.point_rate, f.num_points(), f.num_analog(), f.analog_rate(),
              f.plates.size(), f.events.size(), lo, hi);
  EXPECT_EQ(f.plates.size(), 3u);
  EXPECT_GT(f.events.size(), 0u);
  // A walking knee: near extension at heel strike, about 60° in swing.
  EXPECT_LT(lo, 15);
  EXPECT_GT(hi, 45);
  EXPECT_LT(hi, 80);
}

C3dFile Synthetic(C3dProcessor processor, bool float_storage) {
  C3dFile f;
  f.processor = processor;
  f.float_storage = float_storage;
  f.point_rate = 100;
  f.analog_per_frame = 10;
  f.first_frame = 7;
  f.point_labels = {"RASI", "LASI", "RHEE"};
  f.point_descriptions = {"", "left", ""};
  const int frames = 50;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1500, 1500);
  f.points.resize(frames, 9);
  f.residuals.resize(frames, 3);
  for (int fr = 0; fr < frames; ++fr)
    for (int p = 0; p < 3; ++p) {
      for (int a = 0; a < 3; ++a) f.points(fr, 3 * p + a) = u(rng);
      f.residuals(fr, p) = 0.5;
    }
  f.points.block<1, 3>(4, 3).setConstant(NAN);
  f.residuals(4, 1) = -1;
  f.analog_labels = {"Fx1", "Fy1", "Fz1", "Mx1", "My1", "Mz1"};
  f.analog_units = {"N", "N", "N", "Nmm", "Nmm", "Nmm"};
  f.analog.resize(frames * 10, 6);
  for (long i = 0; i < f.analog.size(); ++i) f.analog.data()[i] = u(rng);
  C3dForcePlate p;
  p.type = 4;
  p.channels = {0, 1, 2, 3, 4, 5};
  p.corners = {Eigen::Vector3d(500, 300, 0), Eigen::Vector3d(0, 300, 0), Eigen::Vector3d(0, 0, 0),
               Eigen::Vector3d(500, 0, 0)};
  p.origin = {1, -2, -40};
  p.cal = Eigen::MatrixXd::Random(6, 6);
  f.plates.push_back(p);
  f.events = {{"Left", "Foot Strike", 0.31}, {"Right", "Foot Off", 61.25}};
  return f;
}

TEST(C3d, WriterRoundTripsInEveryFormat) {
  for (C3dProcessor proc : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kSgi})
    for (bool fl : {true, false}) {
      SCOPED_TRACE(std::to_string(static_cast<int>(proc)) + (fl ? " float" : " integer"));
      const C3dFile a = Synthetic(proc, fl);
      const C3dFile b = ReadC3d(WriteC3d(a), "round trip");
      EXPECT_EQ(b.processor, proc);
      EXPECT_EQ(b.float_storage, fl);
      EXPECT_EQ(b.point_labels, a.point_labels);
      EXPECT_EQ(b.point_descriptions, a.point_descriptions);
      EXPECT_EQ(b.analog_units, a.analog_units);
      EXPECT_EQ(b.first_frame, 7);
      EXPECT_DOUBLE_EQ(b.point_rate, 100);
      EXPECT_DOUBLE_EQ(b.analog_rate(), 1000);
      ASSERT_EQ(b.num_frames(), a.num_frames());
      EXPECT_TRUE(std::isnan(b.points(4, 3)));
      EXPECT_EQ(b.residuals(4, 1), -1);
      // Float storage keeps single precision; integers keep 1/32000 of the range.
      const double tol = fl ? 1e-3 : 1500.0 / 32000;
      for (int fr = 0; fr < a.num_frames(); ++fr)
        for (int c = 0; c < 9; ++c)
          if (!std::isnan(a.points(fr, c))) {
            ASSERT_NEAR(b.points(fr, c), a.points(fr, c), tol);
          }
      EXPECT_LT((b.analog - a.analog).cwiseAbs().maxCoeff(), tol);
      ASSERT_EQ(b.plates.size(), 1u);
      EXPECT_LT((b.plates[0].cal - a.plates[0].cal).cwiseAbs().maxCoeff(), 1e-6);
      EXPECT_EQ(b.plates[0].channels, a.plates[0].channels);
      EXPECT_LT((b.plates[0].origin - a.plates[0].origin).norm(), 1e-5);
      ASSERT_EQ(b.events.size(), 2u);
      EXPECT_EQ(b.events[1].label, "Foot Off");
      EXPECT_EQ(b.events[1].context, "Right");
      EXPECT_NEAR(b.events[1].time, 61.25, 1e-4);
    }
}

TEST(C3d, AFileWithPlatesButNoFramesReads) {  // found by the fuzzer
  C3dFile a = Synthetic(C3dProcessor::kIntel, true);
  a.points.resize(0, 9), a.residuals.resize(0, 3), a.analog.resize(0, 6);
  a.plates[0].type = 2;
  const C3dFile b = ReadC3d(WriteC3d(a), "empty.c3d");
  EXPECT_EQ(b.num_frames(), 0);
  EXPECT_EQ(b.plates.size(), 1u);
}

TEST(C3d, RejectsTruncatedAndGarbageInputWithAClearError) {
  const std::string good = WriteC3d(Synthetic(C3dProcessor::kIntel, true));
  auto error = [](const std::string& bytes) -> std::string {
    try {
      ReadC3d(bytes, "x.c3d");
    } catch (const FormatError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error(good.substr(0, 100)).find("shorter than its 512-byte header"), std::string::npos);
  EXPECT_NE(error(good.substr(0, good.size() - 1024)).find("truncated"), std::string::npos);
  EXPECT_NE(error(std::string(2048, 'x')).find("not a C3D file"), std::string::npos);
  std::string bad_proc = good;
  bad_proc[512 + 3] = 99;
  EXPECT_NE(error(bad_proc).find("processor type 99"), std::string::npos);
  // Random corruption of the parameter section never crashes.
  std::mt19937 rng(1);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string b = good;
    for (int k = 0; k < 8; ++k) b[512 + rng() % 1024] = static_cast<char>(rng());
    try {
      ReadC3d(b, "x.c3d");
    } catch (const FormatError&) {
    }
  }
}

}  // namespace
}  // namespace myolive::files
