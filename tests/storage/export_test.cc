// Exports read back by our OpenSim-format readers: the values, the labels, and the conventions
// and provenance in every header.
#include "storage/export.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <sstream>

#include "storage/opensim_files.h"
#include "storage/recorder.h"
#include "tests/storage/temp_db.h"

namespace myolive::storage {
namespace {

struct RecordedTrial {
  // One file per test: ctest runs the tests of this file in parallel processes.
  std::string file = testing::TempDb(std::string("export-") +
                                     ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".db");
  int64_t trial = 0;
  ExportNames names;
  RecordedTrial() {
    names.coordinates = {"q0", "q1"};
    names.efforts = {"e0", "e1"};
    names.muscles = {"m0"};
    names.markers = {"A", "B", "C"};
    names.feet = {"foot_r"};
    Recorder r(file);
    trial = r.Start({"t", "", "olga", 100});
    for (uint64_t n = 0; n < 50; ++n) {
      // Points: B, a NaN column, a ghost, A (labels index the finite points: B, ghost, A).
      v1::RawFrame raw;
      raw.set_number(n), raw.set_time(0.01 * n);
      for (float v : {0.2f, 0.f, 1.f, NAN, NAN, NAN, 5.f, 5.f, 5.f, 0.1f * n, 0.f, 1.f}) raw.add_points(v);
      v1::ServerMessage m;
      v1::Frame* f = m.mutable_frame();
      f->set_number(n), f->set_time(0.01 * n);
      f->add_coordinates(0.5f), f->add_coordinates(-0.01f * n);
      f->add_efforts(70.f), f->add_efforts(-7.f);
      f->add_muscle_activations(0.25f);
      for (int l : {1, -1, 0}) f->add_point_labels(l);
      auto* foot = f->add_feet();
      for (float v : {1.f, 2.f, 700.f}) foot->add_force(v);
      r.Push(raw, std::make_shared<const std::string>(m.SerializeAsString()));
    }
    r.Stop("{\"scaleFactors\":[1.05,0.97],\"subjectMass\":70,\"model\":\"m\",\"protocol\":\"p\"}");
  }
};

std::string Header(const std::string& s) { return s.substr(0, s.find("endheader")); }

TEST(Export, TimeSeriesRoundTripThroughTheStorageReader) {
  RecordedTrial rt;
  Database db(rt.file);
  for (auto format : {ExportFormat::kSto, ExportFormat::kMot}) {
    const std::string s = ExportTrial(db, rt.trial, rt.names, {ExportWhat::kTorques, format, true});
    std::istringstream in(s);
    const files::TimeSeries t = files::ReadStorage(in, "export");
    ASSERT_EQ(t.num_rows(), 50);
    EXPECT_EQ(t.labels, rt.names.efforts);
    EXPECT_NEAR(t.data(10, t.Column("e0")), 1.0, 1e-6);  // 70 N·m / 70 kg
    EXPECT_NEAR(t.time[10], 0.1, 1e-12);
    for (const char* key : {"conventions=joint moments on the child", "N*m/kg", "scale_factors=1.05 0.97",
                            "subject_mass_kg=70", "software=myolive", "filter=ekf-k"})
      EXPECT_NE(Header(s).find(key), std::string::npos) << key << " in\n" << Header(s);
  }
  const std::string k = ExportTrial(db, rt.trial, rt.names, {ExportWhat::kKinematics, ExportFormat::kMot});
  std::istringstream in(k);
  const files::TimeSeries t = files::ReadStorage(in, "kinematics");
  EXPECT_FALSE(t.in_degrees);
  EXPECT_NEAR(t.data(20, 1), -0.2, 1e-6);
}

TEST(Export, MarkersAreTheLabeledMeasuredPointsInTrc) {
  RecordedTrial rt;
  Database db(rt.file);
  const std::string s = ExportTrial(db, rt.trial, rt.names, {ExportWhat::kMarkers, ExportFormat::kTrc});
  std::istringstream in(s);
  const files::MarkerTable m = files::ReadTrc(in, "export");
  ASSERT_EQ(m.num_frames(), 50);
  EXPECT_EQ(m.names, rt.names.markers);
  EXPECT_DOUBLE_EQ(m.rate, 100);
  // Frame 10: A at (1, 0, 1), B at (0.2, 0, 1), C missing; the ghost nowhere.
  EXPECT_NEAR(m.xyz(10, 0), 1.0, 1e-6);
  EXPECT_NEAR(m.xyz(10, 3), 0.2, 1e-6);
  EXPECT_NEAR(m.xyz(10, 5), 1.0, 1e-6);
  EXPECT_TRUE(std::isnan(m.xyz(10, 6)));
}

TEST(Export, CsvStatesUnitsAndConventionsAndRejectsWhatDoesNotFit) {
  RecordedTrial rt;
  Database db(rt.file);
  const std::string s = ExportTrial(db, rt.trial, rt.names, {ExportWhat::kGrf, ExportFormat::kCsv});
  EXPECT_NE(s.find("# conventions: ground reaction force"), std::string::npos);
  EXPECT_NE(s.find("# units: N|m"), std::string::npos);
  EXPECT_NE(s.find("time_s,foot_r_force_x,foot_r_force_y,foot_r_force_z,foot_r_cop_x"), std::string::npos);
  EXPECT_NE(s.find("\n0.1,1,2,700,0,0,0\n"), std::string::npos) << s.substr(0, 800);
  EXPECT_THROW(ExportTrial(db, rt.trial, rt.names, {ExportWhat::kMarkers, ExportFormat::kSto}), std::invalid_argument);
  EXPECT_THROW(ExportTrial(db, rt.trial, rt.names, {ExportWhat::kTorques, ExportFormat::kTrc}), std::invalid_argument);
  EXPECT_THROW(ExportTrial(db, 999, rt.names, {}), std::invalid_argument);
  EXPECT_THROW(ParseExportFormat("c3d"), std::invalid_argument);
  EXPECT_THROW(ParseExportWhat("'; DROP TABLE trials; --"), std::invalid_argument);
}

}  // namespace
}  // namespace myolive::storage
