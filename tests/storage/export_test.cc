// Exports read back by our OpenSim-format readers: the values, the labels, and the conventions
// and provenance in every header.
#include "storage/export.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <sstream>

#include "drivers/replay/c3d_trial.h"
#include "formats/c3d.h"
#include "formats/opensim_files.h"
#include "storage/recorder.h"
#include "tests/storage/stores.h"

namespace myolive::storage {
namespace {

struct RecordedTrial {
  std::string file;  // a fresh store of the test's engine
  int64_t trial = 0;
  ExportNames names;
  explicit RecordedTrial(std::string where) : file(std::move(where)) {
    names.coordinates = {"q0", "q1"};
    names.efforts = {"e0", "e1"};
    names.muscles = {"m0"};
    names.markers = {"A", "B", "C"};
    names.feet = {"foot_r"};
    ExportNames::Plate plate;  // 0.6 × 0.4 m at x ∈ [0, 0.6], y ∈ [0, 0.4], facing up, origin 4 cm below
    plate.corners = {Eigen::Vector3d(0.6, 0.4, 0), Eigen::Vector3d(0, 0.4, 0), Eigen::Vector3d(0, 0, 0),
                     Eigen::Vector3d(0.6, 0, 0)};
    plate.center = Eigen::Vector3d(0.3, 0.2, 0);
    plate.origin = Eigen::Vector3d(0.3, 0.2, -0.04);
    names.plates = {plate};
    Recorder r(file);
    trial = r.Start({"t", "", "olga", 100});
    for (uint64_t n = 0; n < 50; ++n) {
      // Points: B, a NaN column, a ghost, A (labels index the finite points: B, ghost, A).
      v1::RawFrame raw;
      raw.set_number(n), raw.set_time(0.01 * n);
      for (float v : {0.2f, 0.f, 1.f, NAN, NAN, NAN, 5.f, 5.f, 5.f, 0.1f * n, 0.f, 1.f}) raw.add_points(v);
      // One plate: the reaction on the subject and its moment about the transducer origin.
      for (float v : {10.f + n, -5.f, 700.f + n, 3.f, -40.f, 0.5f * n}) raw.add_plates(v);
      v1::ServerMessage m;
      v1::Frame* f = m.mutable_frame();
      f->set_number(n), f->set_time(0.01 * n);
      f->add_coordinates(0.5f), f->add_coordinates(-0.01f * n);
      f->add_efforts(70.f), f->add_efforts(-7.f);
      f->add_muscle_activations(0.25f);
      for (int l : {1, -1, 0}) f->add_point_labels(l);
      auto* foot = f->add_feet();
      for (float v : {1.f, 2.f, 700.f}) foot->add_force(v);
      if (n == 30) {  // a gait event found at frame 30, its time before it
        v1::GaitEvent* g = f->add_gait_events();
        g->set_side(1), g->set_kind(v1::GaitEvent::FOOT_OFF), g->set_source(v1::GaitEvent::KINEMATIC);
        g->set_time(0.215);
      }
      r.Push(raw, std::make_shared<const std::string>(m.SerializeAsString()));
    }
    r.Stop("{\"scaleFactors\":[1.05,0.97],\"subjectMass\":70,\"model\":\"m\",\"protocol\":\"p\"}");
  }
};

class Export : public ::testing::TestWithParam<Engine> {};
INSTANTIATE_TEST_SUITE_P(Engines, Export, ::testing::Values(Engine::kSqlite, Engine::kPostgres), testing::EngineName);

std::string Header(const std::string& s) { return s.substr(0, s.find("endheader")); }

TEST_P(Export, TimeSeriesRoundTripThroughTheStorageReader) {
  MYOLIVE_FRESH_STORE(where);
  RecordedTrial rt(where);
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

TEST_P(Export, MarkersAreTheLabeledMeasuredPointsInTrc) {
  MYOLIVE_FRESH_STORE(where);
  RecordedTrial rt(where);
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

TEST_P(Export, CsvStatesUnitsAndConventionsAndRejectsWhatDoesNotFit) {
  MYOLIVE_FRESH_STORE(where);
  RecordedTrial rt(where);
  Database db(rt.file);
  const std::string s = ExportTrial(db, rt.trial, rt.names, {ExportWhat::kGrf, ExportFormat::kCsv});
  EXPECT_NE(s.find("# conventions: ground reaction force"), std::string::npos);
  EXPECT_NE(s.find("# units: N|m"), std::string::npos);
  EXPECT_NE(s.find("time_s,foot_r_force_x,foot_r_force_y,foot_r_force_z,foot_r_cop_x"), std::string::npos);
  EXPECT_NE(s.find("\n0.1,1,2,700,0,0,0\n"), std::string::npos) << s.substr(0, 800);
  EXPECT_THROW(ExportTrial(db, rt.trial, rt.names, {ExportWhat::kMarkers, ExportFormat::kSto}), std::invalid_argument);
  EXPECT_THROW(ExportTrial(db, rt.trial, rt.names, {ExportWhat::kTorques, ExportFormat::kTrc}), std::invalid_argument);
  EXPECT_THROW(ExportTrial(db, 999, rt.names, {}), std::invalid_argument);
  EXPECT_THROW(ParseExportFormat("xlsx"), std::invalid_argument);
  EXPECT_EQ(ParseExportFormat("c3d"), ExportFormat::kC3d);
  EXPECT_THROW(ParseExportWhat("'; DROP TABLE trials; --"), std::invalid_argument);
}

// The gait tables from a trial's frames: every complete stride in the steps, and each plausible
// one's clinical variables of its side at 0–100 % of its cycle. The values are linear in time
// (R: 100 t, L: −50 t), so each percent's value is known exactly. A stride begun before the
// trial's first frame has no cycle.
TEST_P(Export, StepsAndCyclesFromTheFramesStrides) {
  MYOLIVE_FRESH_STORE(file);
  int64_t trial = 0;
  {
    Recorder r(file);
    trial = r.Start({"walk", "", "olga", 100});
    for (uint64_t n = 0; n < 120; ++n) {
      v1::RawFrame raw;
      raw.set_number(n), raw.set_time(0.01 * n);
      v1::ServerMessage m;
      v1::Frame* f = m.mutable_frame();
      f->set_number(n), f->set_time(0.01 * n);
      f->add_clinical(static_cast<float>(n)), f->add_clinical(static_cast<float>(-0.5 * n));
      auto stride = [&](int side, double strike, double next, const char* implausible) {
        v1::GaitStride* g = f->add_gait_strides();
        g->set_side(side), g->set_complete(true), g->set_strike(strike), g->set_foot_off(strike + 0.6 * (next - strike));
        g->set_next_strike(next), g->set_stride_time(static_cast<float>(next - strike)), g->set_kam_first(0.31f);
        g->set_implausible(implausible);
      };
      if (n == 50) stride(0, -0.45, 0.05, "");  // begun before the trial: no cycle
      if (n == 60) stride(0, 0.05, 0.55, "");
      if (n == 100) stride(1, 0.30, 0.95, "unlike the others");
      if (n == 110) stride(1, 0.25, 1.05, "");
      r.Push(raw, std::make_shared<const std::string>(m.SerializeAsString()));
    }
    r.Stop("{\"subjectMass\":70}");
  }
  Database db(file);
  ExportNames names;
  names.clinical = {"RKneeAngles_X", "LKneeAngles_X"};
  const std::string steps = ExportTrial(db, trial, names, {ExportWhat::kSteps, ExportFormat::kCsv});
  EXPECT_NE(steps.find("# conventions: one row per stride"), std::string::npos);
  EXPECT_NE(steps.find("\nRight,0.0500,0.3500,0.5500,0.5000,"), std::string::npos) << steps;
  EXPECT_NE(steps.find(",unlike the others,0\n"), std::string::npos) << steps;
  const std::string cycles = ExportTrial(db, trial, names, {ExportWhat::kCycles, ExportFormat::kCsv});
  std::istringstream in(cycles.substr(cycles.find("side,stride,percent")));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "side,stride,percent,KneeAngles_X");
  int rows = 0;
  while (std::getline(in, line)) {
    char side[8];
    int stride = 0, k = 0;
    double v = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%7[^,],%d,%d,%lf", side, &stride, &k, &v), 4) << line;
    const bool right = std::string(side) == "Right";
    EXPECT_EQ(stride, right ? 2 : 4) << line;  // the first begun before the frames, the third implausible
    const double t = right ? 0.05 + 0.5 * k / 100 : 0.25 + 0.8 * k / 100;
    EXPECT_NEAR(v, right ? 100 * t : -50 * t, 1e-3) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 2 * 101);
  EXPECT_THROW(ExportTrial(db, trial, names, {ExportWhat::kSteps, ExportFormat::kSto}), std::invalid_argument);
}

TEST_P(Export, C3dRoundTripsThroughOurReaderInLabTerms) {
  MYOLIVE_FRESH_STORE(where);
  RecordedTrial rt(where);
  Database db(rt.file);
  db.Exec("INSERT INTO events (trial_id, time, kind, message) VALUES (" + std::to_string(rt.trial) +
          ", 0.25, 'foot strike', 'right')");
  const ExportOptions o{ExportWhat::kMarkers, ExportFormat::kC3d};
  EXPECT_EQ(ExportFileName(rt.trial, o), "trial-" + std::to_string(rt.trial) + "-take.c3d");
  const std::string bytes = ExportTrial(db, rt.trial, rt.names, o);
  const replay::C3dTrial t = replay::ToTrial(files::ReadC3d(bytes, "export.c3d"));
  // Markers: the labeled measured points (as the TRC export), in metres, z up.
  ASSERT_EQ(t.markers.num_frames(), 50);
  EXPECT_EQ(t.markers.names, rt.names.markers);
  EXPECT_NEAR(t.markers.time[10], 0.1, 1e-9);
  EXPECT_NEAR(t.markers.xyz(10, 0), 1.0, 1e-6);  // A = (0.1 n, 0, 1)
  EXPECT_NEAR(t.markers.xyz(10, 2), 1.0, 1e-6);
  EXPECT_NEAR(t.markers.xyz(10, 3), 0.2, 1e-6);  // B
  EXPECT_TRUE(std::isnan(t.markers.xyz(10, 6)));  // C never seen
  // Plates: the same geometry and the same samples within float precision.
  ASSERT_EQ(t.plates.size(), 1u);
  for (int k = 0; k < 4; ++k) EXPECT_LT((t.plates[0].corners[k] - rt.names.plates[0].corners[k]).norm(), 1e-6);
  EXPECT_LT((t.plates[0].origin - rt.names.plates[0].origin).norm(), 1e-6);
  for (int n : {0, 17, 49}) {
    const biomech::PlateSample& s = t.samples[n][0];
    EXPECT_LT((s.f_W - Eigen::Vector3d(10 + n, -5, 700 + n)).norm(), 1e-3) << n;
    EXPECT_LT((s.n_WO - Eigen::Vector3d(3, -40, 0.5 * n)).norm(), 1e-3) << n;
  }
  // Its centre of pressure is where the sample puts it.
  const biomech::PlateReading r = biomech::CalcPlateReading(t.plates[0], t.samples[17][0]);
  const biomech::PlateReading e = biomech::CalcPlateReading(
      t.plates[0], {Eigen::Vector3d(27, -5, 717), Eigen::Vector3d(3, -40, 8.5)});
  EXPECT_LT((r.cop_W - e.cop_W).norm(), 1e-6);
  // Events: the trial's own, and the frames' gait events in Vicon's labels and contexts.
  const files::C3dFile f = files::ReadC3d(bytes, "export.c3d");
  ASSERT_EQ(f.events.size(), 2u);
  EXPECT_EQ(f.events[0].label, "foot strike");
  EXPECT_NEAR(f.events[0].time, 0.25, 1e-6);
  EXPECT_EQ(f.events[1].context, "Left");
  EXPECT_EQ(f.events[1].label, "Foot Off");
  EXPECT_NEAR(f.events[1].time, 0.215, 1e-6);
}

}  // namespace
}  // namespace myolive::storage
