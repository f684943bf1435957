#include "formats/opensim_files.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "tests/shared_data.h"

namespace myolive::files {
namespace {

std::string Error(const std::function<void()>& f) {
  try {
    f();
  } catch (const FormatError& e) {
    return e.what();
  }
  return "no error";
}

MarkerTable SmallTable() {
  MarkerTable t;
  t.rate = 100;
  t.names = {"RASI", "L.Knee"};
  t.time = {0.0, 0.01, 0.02};
  t.xyz.resize(3, 6);
  t.xyz << 0.1, 0.2, 1.0, -0.3, 0.4, 0.5,  //
      0.11, 0.21, 1.01, NAN, NAN, NAN,     //
      0.12, 0.22, 1.02, -0.31, 0.41, 0.51;
  return t;
}

const char* kTrcHeader =
    "PathFileType\t4\t(X/Y/Z)\tx.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
    "OrigNumFrames\n";

TEST(Trc, RoundTripWithMissingMarkerAndAxisConversion) {
  const MarkerTable t = SmallTable();
  for (UpAxis up : {UpAxis::kY, UpAxis::kZ}) {
    for (const char* units : {"mm", "m"}) {
      std::stringstream s;
      WriteTrc(s, t, "x.trc", up, units);
      const MarkerTable u = ReadTrc(s, "x.trc", up);
      EXPECT_EQ(u.names, t.names);
      EXPECT_EQ(u.time, t.time);
      EXPECT_DOUBLE_EQ(u.rate, 100);
      ASSERT_EQ(u.xyz.rows(), 3);
      for (int i = 0; i < 18; ++i) {
        const double a = t.xyz.data()[i], b = u.xyz.data()[i];
        if (std::isnan(a)) EXPECT_TRUE(std::isnan(b));
        else EXPECT_NEAR(a, b, 1e-12);
      }
    }
  }
}

TEST(Trc, YUpFileIsRotatedToZUp) {
  std::stringstream s;
  s << kTrcHeader << "100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n\n"
    << "1\t0\t10\t1000\t30\n";
  const MarkerTable t = ReadTrc(s, "s");
  // OpenSim (x fwd, y up, z right) -> myolive (x fwd, y left, z up).
  EXPECT_NEAR(t.xyz(0, 0), 0.010, 1e-15);
  EXPECT_NEAR(t.xyz(0, 1), -0.030, 1e-15);
  EXPECT_NEAR(t.xyz(0, 2), 1.000, 1e-15);
}

TEST(Trc, MalformedFilesGiveClearErrors) {
  auto read = [](const std::string& text) {
    return Error([&] {
      std::stringstream s(text);
      ReadTrc(s, "bad.trc");
    });
  };
  const std::string ok_labels = "Frame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n\n";
  EXPECT_NE(read("hello\n").find("must start with PathFileType"), std::string::npos);
  EXPECT_NE(read("PathFileType\t4\n").find("file ends early"), std::string::npos);
  EXPECT_NE(read(std::string(kTrcHeader) + "100\t100\t2\t1\tmm\t100\t1\t2\n" + ok_labels +
                 "1\t0\t1\t2\t3\n")
                .find("expected 2 frames (NumFrames), got 1 (truncated?)"),
            std::string::npos);
  EXPECT_NE(read(std::string(kTrcHeader) + "100\t100\t1\t2\tmm\t100\t1\t1\n" + ok_labels)
                .find("expected 2 marker names"),
            std::string::npos);
  EXPECT_NE(read(std::string(kTrcHeader) + "100\t100\t1\t1\tmm\t100\t1\t1\n" + ok_labels +
                 "1\t0\t1\tNaN\t3\n")
                .find("NaN is not a finite number"),
            std::string::npos);
  EXPECT_NE(read(std::string(kTrcHeader) + "100\t100\t1\t1\tmm\t100\t1\t1\n" + ok_labels +
                 "1\t0\t1\t1e300\t3\n")
                .find("implausibly large"),
            std::string::npos);
  EXPECT_NE(read(std::string(kTrcHeader) + "100\t100\t1\t1\tinch\t100\t1\t1\n" + ok_labels)
                .find("Units must be mm, cm or m"),
            std::string::npos);
  EXPECT_NE(read(std::string(kTrcHeader) + "100\t100\t1\t1\tmm\t100\t1\t1\n" + ok_labels +
                 "1\t0\t1\t\t3\n")
                .find("has 2 of 3 coordinates"),
            std::string::npos);
  EXPECT_NE(read(std::string(kTrcHeader) + "100\t100\t1\t1\tmm\t100\t1\t1\n" + ok_labels +
                 "1\t0\t1\t2\t3\t4\n")
                .find("expected 5 fields, got 6"),
            std::string::npos);
  EXPECT_NE(read(std::string(kTrcHeader) + "100\t100\t1\t1\tmm\t100\t1\t1\n" +
                 "Frame#\tTime\tA\t\t\n\t\tX1\tY2\tZ1\n")
                .find("must be Y1"),
            std::string::npos);
}

TEST(Storage, RoundTrip) {
  TimeSeries t;
  t.name = "torques";
  t.labels = {"knee_r_y", "hip_l_x"};
  t.time = {0, 0.01};
  t.data.resize(2, 2);
  t.data << 1.5, -2.25, 1e-17, 3.0 / 7.0;
  t.metadata = {{"units", "N*m"}};
  std::stringstream s;
  WriteStorage(s, t);
  const TimeSeries u = ReadStorage(s, "t.sto");
  EXPECT_EQ(u.name, "torques");
  EXPECT_EQ(u.labels, t.labels);
  EXPECT_EQ(u.time, t.time);
  EXPECT_EQ(u.data, t.data);  // shortest round-trip formatting is exact
  EXPECT_EQ(u.metadata, t.metadata);
  EXPECT_EQ(u.Column("hip_l_x"), 1);
}

TEST(Storage, MalformedFilesGiveClearErrors) {
  auto read = [](const std::string& text) {
    return Error([&] {
      std::stringstream s(text);
      ReadStorage(s, "bad.mot");
    });
  };
  const std::string head = "x\nversion=1\nnRows=2\nnColumns=2\ninDegrees=no\nendheader\ntime\ta\n";
  EXPECT_NE(read("x\nversion=1\n").find("ends before the endheader"), std::string::npos);
  EXPECT_NE(read(head + "0\t1\n").find("nRows says 2 but there are 1 rows (truncated?)"),
            std::string::npos);
  EXPECT_NE(read(head + "0\t1\n0.1\n").find("expected 2 values, got 1"), std::string::npos);
  EXPECT_NE(read(head + "0\t1\n0.1\tnan\n").find("nan is not a finite number"), std::string::npos);
  EXPECT_NE(read(head + "0\t1\n0.1\t1e400\n").find("is not a"), std::string::npos);
  EXPECT_NE(read(head + "0\t1\n0.1\t2e12\n").find("implausibly large"), std::string::npos);
  EXPECT_NE(read("x\nnColumns=3\nendheader\ntime\ta\n").find("nColumns says 3"),
            std::string::npos);
  EXPECT_NE(read("x\nendheader\nfoo\ta\n").find("first column label must be 'time'"),
            std::string::npos);
  EXPECT_NE(read("x\ninDegrees=maybe\nendheader\n").find("inDegrees must be yes or no"),
            std::string::npos);
}

TEST(RealData, RajagopalWalkTrc) {
  MYOLIVE_REQUIRE_SHARED_DATA(path, "opensim/rajagopal/motion_capture_walk.trc");
  const MarkerTable t = ReadTrcFile(path);
  EXPECT_EQ(t.num_markers(), 41);
  EXPECT_EQ(t.num_frames(), 238);
  EXPECT_DOUBLE_EQ(t.rate, 100);
  EXPECT_EQ(t.names[0], "R.Shoulder");
  // First frame of R.Shoulder in the file: -652.630, 1529.542, -94.520 mm (y up).
  EXPECT_NEAR(t.xyz(0, 0), -0.652630, 1e-12);
  EXPECT_NEAR(t.xyz(0, 1), 0.094520, 1e-12);
  EXPECT_NEAR(t.xyz(0, 2), 1.529542, 1e-12);
}

TEST(RealData, RajagopalStaticTrc) {
  MYOLIVE_REQUIRE_SHARED_DATA(path, "opensim/rajagopal/static_walk_1.trc");
  const MarkerTable t = ReadTrcFile(path);
  EXPECT_GT(t.num_frames(), 0);
  EXPECT_GT(t.num_markers(), 30);
}

TEST(RealData, RajagopalGrfMot) {
  MYOLIVE_REQUIRE_SHARED_DATA(path, "opensim/rajagopal/grf_walk.mot");
  const TimeSeries t = ReadStorageFile(path);
  EXPECT_EQ(t.num_rows(), 4778);
  EXPECT_EQ(t.labels.size(), 18u);
  EXPECT_EQ(t.labels[0], "ground_force_r_vx");
  EXPECT_FALSE(t.in_degrees);
  EXPECT_NEAR(t.data(0, t.Column("ground_force_r_px")), 346.097838, 1e-9);
}

}  // namespace
}  // namespace myolive::files
