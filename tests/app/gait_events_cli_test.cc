// Gait events and strides through `process` (events.csv, steps.csv) against independent
// answers: the virtual lab's exact contact instants (truth_events.csv), a Plug-in Gait trial's
// own events (its C3D EVENT group, placed in Vicon Nexus), and the strides recomputed offline
// from the whole take's events and clinical.sto.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "formats/c3d.h"
#include "formats/opensim_files.h"
#include "tests/app/run_cli.h"
#include "tests/shared_data.h"

namespace myolive {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;

struct Event {
  double time = 0;
  std::string side, kind, source;
};

// Rows of time,side,event[,source].
std::vector<Event> ReadEvents(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<Event> out;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    Event e;
    std::string t;
    std::getline(ss, t, ','), std::getline(ss, e.side, ','), std::getline(ss, e.kind, ',');
    std::getline(ss, e.source, ',');
    e.time = std::stod(t);
    out.push_back(e);
  }
  return out;
}

// Each reference event matched to the nearest of ours of its side and kind, one to one; the
// worst error per source and what is left over on either side.
struct Match {
  double worst_plate = 0, worst_kinematic = 0;
  int matched = 0, plate = 0, kinematic = 0;
  std::vector<Event> missed, extra;
};

Match MatchEvents(const std::vector<Event>& reference, std::vector<Event> ours, double window) {
  Match m;
  std::vector<bool> used(ours.size(), false);
  for (const Event& r : reference) {
    int best = -1;
    for (size_t i = 0; i < ours.size(); ++i)
      if (!used[i] && ours[i].side == r.side && ours[i].kind == r.kind &&
          std::abs(ours[i].time - r.time) < window &&
          (best < 0 || std::abs(ours[i].time - r.time) < std::abs(ours[best].time - r.time)))
        best = static_cast<int>(i);
    if (best < 0) {
      m.missed.push_back(r);
      continue;
    }
    used[best] = true;
    ++m.matched;
    const double err = std::abs(ours[best].time - r.time);
    if (ours[best].source == "plate")
      ++m.plate, m.worst_plate = std::max(m.worst_plate, err);
    else
      ++m.kinematic, m.worst_kinematic = std::max(m.worst_kinematic, err);
  }
  for (size_t i = 0; i < ours.size(); ++i)
    if (!used[i]) m.extra.push_back(ours[i]);
  return m;
}

std::string List(const std::vector<Event>& v) {
  std::string s;
  char buf[96];
  for (const Event& e : v) {
    std::snprintf(buf, sizeof buf, " %.3f %s %s %s;", e.time, e.side.c_str(), e.kind.c_str(), e.source.c_str());
    s += buf;
  }
  return s;
}

// Rows of a CSV with a header, as maps from column name to text.
std::vector<std::map<std::string, std::string>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < names.size(); ++i) std::getline(ss, row[names[i]], ',');
    rows.push_back(row);
  }
  return rows;
}

// A minute of the virtual lab's gait with the 2025 paper's noise (passes out and back with
// turns between) against the motion's exact contact instants — the acceptance of the
// gait-cycle issue: plate events within 20 ms, kinematic ones within 40 ms, none missed (also
// each pass's first foot off from standing and its last strike), none extra (none while
// turning on the spot).
TEST(GaitEventsCli, VirtualGaitPlateEventsAgreeWithTheTruthsContacts) {
  const std::string dir = (fs::temp_directory_path() / "myolive_gait_events").string();
  fs::remove_all(dir);
  std::string log;
  ASSERT_EQ(RunCli("synth --motion gait --duration 60 --seed 11 --out " + dir, &log), 0) << log;
  ASSERT_EQ(RunCli("process --markers " + dir + "/markers.trc --forces " + dir + "/forces.mot --subject " + dir +
                       "/subject.json --out " + dir,
                   &log),
            0)
      << log;
  const std::vector<Event> truth = ReadEvents(dir + "/truth_events.csv");
  const std::vector<Event> ours = ReadEvents(dir + "/events.csv");
  ASSERT_GT(truth.size(), 60u);
  const Match m = MatchEvents(truth, ours, 0.2);
  std::printf("virtual gait: %zu true events, %d matched (%d plate, worst %.1f ms; %d kinematic, worst %.1f ms), "
              "%zu missed, %zu extra\n",
              truth.size(), m.matched, m.plate, 1e3 * m.worst_plate, m.kinematic, 1e3 * m.worst_kinematic,
              m.missed.size(), m.extra.size());
  std::printf("missed:%s\nextra:%s\n", List(m.missed).c_str(), List(m.extra).c_str());
  EXPECT_GE(m.plate, 20);  // 24: two plates, 6 passes
  EXPECT_LE(m.worst_plate, 0.020);
  EXPECT_GE(m.kinematic, 70);  // 72
  EXPECT_LE(m.worst_kinematic, 0.040);
  EXPECT_TRUE(m.missed.empty());
  EXPECT_TRUE(m.extra.empty());
  // Walking speed per plausible stride against the truth's: the pelvis's displacement over the
  // true stride (its strike to the side's next true strike) over its duration.
  const files::TimeSeries truth_sto = files::ReadStorageFile(dir + "/truth.sto");
  const int px = truth_sto.Column("pelvis_tx");
  auto pelvis_x = [&](double t) {
    const auto it = std::lower_bound(truth_sto.time.begin(), truth_sto.time.end(), t);
    const size_t i = std::clamp<size_t>(it - truth_sto.time.begin(), 1, truth_sto.time.size() - 1);
    const double u = (t - truth_sto.time[i - 1]) / (truth_sto.time[i] - truth_sto.time[i - 1]);
    return truth_sto.data(i - 1, px) + u * (truth_sto.data(i, px) - truth_sto.data(i - 1, px));
  };
  std::vector<double> errors;
  for (const auto& row : ReadCsv(dir + "/steps.csv")) {
    if (!row.at("implausible").empty()) continue;
    const double a = std::stod(row.at("strike")), b = std::stod(row.at("next_strike"));
    std::vector<double> strikes;
    for (const Event& e : truth)
      if (e.side == row.at("side") && e.kind == "Foot Strike") strikes.push_back(e.time);
    for (size_t i = 0; i + 1 < strikes.size(); ++i)
      if (std::abs(strikes[i] - a) < 0.2 && std::abs(strikes[i + 1] - b) < 0.2) {
        const double v = std::abs(pelvis_x(strikes[i + 1]) - pelvis_x(strikes[i])) / (strikes[i + 1] - strikes[i]);
        errors.push_back(std::abs(std::stod(row.at("speed")) / v - 1));
      }
  }
  ASSERT_GE(errors.size(), 30u);
  std::sort(errors.begin(), errors.end());
  const size_t within = std::lower_bound(errors.begin(), errors.end(), 0.02) - errors.begin();
  std::printf("speed per stride: %zu strides, median error %.1f %%, %zu within 2 %%, worst %.1f %%\n", errors.size(),
              100 * errors[errors.size() / 2], within, 100 * errors.back());
  EXPECT_LT(errors[errors.size() / 2], 0.02);
  EXPECT_LT(errors.back(), 0.05);
}

// The BTK Plug-in Gait walk with its static through `process` into the fresh folder `dir`.
void ProcessPlugInGaitTrial(const std::string& data, const std::string& dir) {
  fs::remove_all(dir);
  std::string log;
  ASSERT_EQ(RunCli("process --markers " + data + "/PiG_Motion3_FF.c3d --static " + data +
                       "/PiG_Calibration3_FF.c3d --protocol plug_in_gait_lower_body --out " + dir,
                   &log),
            0)
      << log;
}

// The BTK Plug-in Gait walk against the events placed in Vicon Nexus, all twelve found, none
// extra: plate strikes within a frame, kinematic events within two (the acceptance: 3), plate
// offs within 3 (the acceptance wants 2: the file's right foot off at 9.02 s is where its plate
// still reads 86 N — the plate falls through 20 N at 9.045 s at 1 kHz, ours at 9.043 s — while
// its other plate events are within half a frame of the 20 N crossings).
TEST(GaitEventsCli, PlugInGaitTrialPlateEventsAgreeWithTheFilesOwn) {
  MYOLIVE_REQUIRE_SHARED_DATA(data, "c3d/btk");
  const std::string dir = (fs::temp_directory_path() / "myolive_gait_events_pig").string();
  ProcessPlugInGaitTrial(data, dir);
  if (HasFatalFailure()) return;
  const files::C3dFile c3d = files::ReadC3dFile(data + "/PiG_Motion3_FF.c3d");
  std::vector<Event> theirs;
  for (const files::C3dEvent& e : c3d.events) theirs.push_back({e.time, e.context, e.label, ""});
  ASSERT_EQ(theirs.size(), 12u);
  const std::vector<Event> ours = ReadEvents(dir + "/events.csv");
  const double frame = 1 / c3d.point_rate;
  const Match m = MatchEvents(theirs, ours, 0.2);
  std::printf("Plug-in Gait trial: %zu events, %d matched (%d plate, worst %.1f frames; %d kinematic, worst %.1f "
              "frames), %zu missed, %zu extra\n",
              theirs.size(), m.matched, m.plate, m.worst_plate / frame, m.kinematic, m.worst_kinematic / frame,
              m.missed.size(), m.extra.size());
  std::printf("missed:%s\nextra:%s\n", List(m.missed).c_str(), List(m.extra).c_str());
  EXPECT_EQ(m.plate, 6);
  EXPECT_TRUE(m.missed.empty()) << "missed:" << List(m.missed);
  EXPECT_TRUE(m.extra.empty()) << "extra:" << List(m.extra);
  for (const Event& r : theirs)
    for (const Event& o : ours)
      if (o.side == r.side && o.kind == r.kind && std::abs(o.time - r.time) < 0.2) {
        const double frames = o.source == "kinematic" ? 2 : r.kind == "Foot Off" ? 3 : 1;
        EXPECT_LE(std::abs(o.time - r.time), frames * frame + 1e-9) << r.time << " " << r.side << " " << r.kind;
      }
}

// Each stride of steps.csv recomputed from the whole take: its events in events.csv, its peaks
// as the largest clinical.sto values over the stance's halves and the swing (times, not the
// frame loop's per-stride buffers).
TEST(GaitEventsCli, StridesAgreeWithAnOfflineComputationFromTheWholeTake) {
  MYOLIVE_REQUIRE_SHARED_DATA(data, "c3d/btk");
  const std::string dir = (fs::temp_directory_path() / "myolive_gait_strides_pig").string();
  ProcessPlugInGaitTrial(data, dir);
  if (HasFatalFailure()) return;
  const std::vector<Event> events = ReadEvents(dir + "/events.csv");
  const files::TimeSeries clinical = files::ReadStorageFile(dir + "/clinical.sto");
  const auto steps = ReadCsv(dir + "/steps.csv");
  ASSERT_GE(steps.size(), 3u);
  auto peak = [&](const std::string& column, double t0, double t1) {
    const int c = clinical.Column(column);
    double m = NAN;
    for (int i = 0; i < clinical.num_rows(); ++i)
      if (clinical.time[i] >= t0 && clinical.time[i] <= t1 && std::isfinite(clinical.data(i, c)) &&
          !(clinical.data(i, c) <= m))
        m = clinical.data(i, c);
    return m;
  };
  int kinetic = 0;
  for (const auto& row : steps) {
    const std::string side = row.at("side"), p = side == "Right" ? "R" : "L";
    const double strike = std::stod(row.at("strike"));
    // Its events: this strike, the next off and the next strike of the side.
    double off = NAN, next = NAN;
    std::string strike_source, off_source;
    for (const Event& e : events) {
      if (e.side != side) continue;
      if (e.kind == "Foot Strike" && std::abs(e.time - strike) < 1e-3) strike_source = e.source;
      if (e.kind == "Foot Off" && e.time > strike && std::isnan(off)) off = e.time, off_source = e.source;
      if (e.kind == "Foot Strike" && e.time > strike + 1e-3 && std::isnan(next)) next = e.time;
    }
    ASSERT_FALSE(strike_source.empty()) << strike;
    EXPECT_NEAR(std::stod(row.at("foot_off")), off, 1e-3);
    EXPECT_NEAR(std::stod(row.at("next_strike")), next, 1e-3);
    EXPECT_NEAR(std::stod(row.at("stride_time")), next - strike, 1e-3);
    EXPECT_NEAR(std::stod(row.at("stance_pct")), 100 * (off - strike) / (next - strike), 0.02);
    EXPECT_NEAR(std::stod(row.at("knee_flexion_swing")), peak(p + "KneeAngles_X", off, next), 0.01);
    const bool measured = strike_source == "plate" && off_source == "plate";
    EXPECT_EQ(row.at("kinetics_measured"), measured ? "1" : "0") << strike;
    if (!measured) continue;
    ++kinetic;
    const double mid = strike + 0.5 * (off - strike);
    EXPECT_NEAR(std::stod(row.at("kam_first")), peak(p + "KneeMoment_Y", strike, mid), 1e-3);
    EXPECT_NEAR(std::stod(row.at("kam_second")), peak(p + "KneeMoment_Y", mid, off), 1e-3);
    EXPECT_NEAR(std::stod(row.at("ankle_plantarflexor_moment")), peak(p + "AnkleMoment_X", strike, off), 1e-3);
    EXPECT_NEAR(std::stod(row.at("ankle_power")), peak(p + "AnklePower_Z", strike, off), 1e-3);
  }
  EXPECT_GE(kinetic, 2);
}

}  // namespace
}  // namespace myolive
