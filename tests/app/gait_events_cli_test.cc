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

#include "drivers/virtual_lab/motions.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "formats/c3d.h"
#include "formats/opensim_files.h"
#include "server/biomech/force_plates.h"
#include "server/biomech/kinematics.h"
#include "tests/app/run_cli.h"
#include "tests/biomech/test_util.h"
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

// The virtual lab's truth for a stride: its side, true strike and next strike, the whole body's
// centre of mass's displacement over it (m), the heel's rest positions' distance along it (the stride length),
// and from the other heel's rest in between to this one's at the next strike (the step length).
struct TrueStride {
  int side;
  double strike, next, travel, length, step;
};

// From the take that `synth` writes for these options (the same generator, in process): each
// side's strides between its true strikes, the heel (FootContactPoints) where it rests after
// each strike (kHeelSlide after the contact), lengths along the stride's pelvis travel.
std::vector<TrueStride> TrueStrides(const vlab::SynthOptions& o) {
  const vlab::Take take = vlab::GenerateTake(testing::DefaultModel(), o);
  const biomech::Model& m = take.model;
  biomech::KinematicsWorkspace kin(m);
  auto at = [&](double t) {  // frame index
    return std::clamp<int>(static_cast<int>(std::lround(t * o.rate)), 0, take.num_frames() - 1);
  };
  auto heel = [&](int s, double t) {
    biomech::CalcBodyPoses(m, take.z.row(at(t)).transpose(), &kin);
    const int b = m.feet[s];
    return Eigen::Vector3d(kin.p_WB[b] + kin.R_WB[b] * biomech::FootContactPoints(m, b).heel);
  };
  auto com = [&](double t) {
    biomech::CalcBodyPoses(m, take.z.row(at(t)).transpose(), &kin);
    return Eigen::Vector2d(biomech::CenterOfMass(m, kin).head<2>());
  };
  std::vector<double> strikes[2];
  for (const vlab::ContactEvent& e : take.events)
    if (e.strike) strikes[e.side].push_back(e.time);
  std::vector<TrueStride> out;
  for (int s = 0; s < 2; ++s)
    for (size_t i = 0; i + 1 < strikes[s].size(); ++i) {
      const double a = strikes[s][i], b = strikes[s][i + 1];
      const Eigen::Vector2d travel = com(b) - com(a);
      const Eigen::Vector2d u = travel.normalized(), end = heel(s, b + vlab::kHeelSlide).head<2>();
      const Eigen::Vector2d d = end - heel(s, a + vlab::kHeelSlide).head<2>();
      double step = NAN;
      for (const double c : strikes[1 - s])
        if (c > a && c < b) step = (end - heel(1 - s, c + vlab::kHeelSlide).head<2>()).dot(u);
      out.push_back({s, a, b, travel.norm(), d.dot(u), step});
    }
  return out;
}

struct StrideErrors {
  std::vector<double> speed, length, step;  // |ours / truth − 1|, sorted
};

// steps.csv's plausible strides against the truth's (each matched by its strikes within 0.2 s).
StrideErrors CompareStrides(const std::string& steps_csv, const std::vector<TrueStride>& truth) {
  StrideErrors e;
  for (const auto& row : ReadCsv(steps_csv)) {
    if (!row.at("implausible").empty()) continue;
    const int side = row.at("side") == "Right" ? 0 : 1;
    const double a = std::stod(row.at("strike")), b = std::stod(row.at("next_strike"));
    for (const TrueStride& t : truth)
      if (t.side == side && std::abs(t.strike - a) < 0.2 && std::abs(t.next - b) < 0.2) {
        e.speed.push_back(std::abs(std::stod(row.at("speed")) / (t.travel / (t.next - t.strike)) - 1));
        e.length.push_back(std::abs(std::stod(row.at("stride_length")) / t.length - 1));
        const std::string& step = row.at("step_length");
        const double ours = step.empty() ? NAN : std::stod(step);
        // (Not a pass's last step, which brings the foot beside the other: a length near 0.)
        if (t.step > 0.1 && std::isfinite(ours)) e.step.push_back(std::abs(ours / t.step - 1));
      }
  }
  for (auto* v : {&e.speed, &e.length, &e.step}) std::sort(v->begin(), v->end());
  return e;
}

struct VirtualGait {
  Match events;
  StrideErrors strides;
};

// A minute of the virtual lab's gait (seed 11; passes out and back with turns on the spot
// between) through `synth` and `process`: our events against the motion's exact contact
// instants, our strides against the truth's.
VirtualGait RunVirtualGait(const std::string& name, const std::string& noise, const vlab::SynthOptions& o) {
  const std::string dir = (fs::temp_directory_path() / name).string();
  fs::remove_all(dir);
  std::string log;
  VirtualGait g;
  EXPECT_EQ(RunCli("synth --motion gait --duration 60 --seed 11 " + noise + " --out " + dir, &log), 0) << log;
  EXPECT_EQ(RunCli("process --markers " + dir + "/markers.trc --forces " + dir + "/forces.mot --subject " + dir +
                       "/subject.json --out " + dir,
                   &log),
            0)
      << log;
  const std::vector<Event> truth = ReadEvents(dir + "/truth_events.csv");
  EXPECT_GT(truth.size(), 60u);
  g.events = MatchEvents(truth, ReadEvents(dir + "/events.csv"), 0.2);
  const Match& m = g.events;
  std::printf("%s: %zu true events, %d matched (%d plate, worst %.1f ms; %d kinematic, worst %.1f ms), %zu missed, "
              "%zu extra\n",
              name.c_str(), truth.size(), m.matched, m.plate, 1e3 * m.worst_plate, m.kinematic,
              1e3 * m.worst_kinematic, m.missed.size(), m.extra.size());
  std::printf("missed:%s\nextra:%s\n", List(m.missed).c_str(), List(m.extra).c_str());
  g.strides = CompareStrides(dir + "/steps.csv", TrueStrides(o));
  const char* names[3] = {"speed", "stride length", "step length"};
  const std::vector<double>* all[3] = {&g.strides.speed, &g.strides.length, &g.strides.step};
  for (int i = 0; i < 3; ++i)
    if (!all[i]->empty()) {
      const std::vector<double>& e = *all[i];
      const size_t within = std::lower_bound(e.begin(), e.end(), 0.02) - e.begin();
      std::printf("  %s per stride: %zu strides, median error %.1f %%, %zu within 2 %%, worst %.1f %%\n", names[i],
                  e.size(), 100 * e[e.size() / 2], within, 100 * e.back());
    }
  return g;
}

// The gait-cycle issue's acceptance on a minute with the 2025 paper's noise: plate events within
// 20 ms, kinematic ones within 40 ms, none missed (also each pass's first foot off from standing
// and its last strike), none extra (none while turning on the spot); every stride's speed within
// 2 % of the truth's. Stride length within 2 % at the median: the skin artefact (10 mm, on the
// feet's markers) moves single strides' heels by up to 3 %, steps (two feet) more.
TEST(GaitEventsCli, VirtualGaitEventsAndStridesAgreeWithTheTruth) {
  vlab::SynthOptions o;
  o.motion = "gait", o.duration = 60, o.seed = 11;
  const VirtualGait g = RunVirtualGait("myolive_gait_events", "", o);
  const Match& m = g.events;
  EXPECT_GE(m.plate, 20);  // 24: two plates, six passes
  EXPECT_LE(m.worst_plate, 0.020);
  EXPECT_GE(m.kinematic, 70);  // 72
  EXPECT_LE(m.worst_kinematic, 0.040);
  EXPECT_TRUE(m.missed.empty());
  EXPECT_TRUE(m.extra.empty());
  ASSERT_GE(g.strides.speed.size(), 30u);
  EXPECT_LT(g.strides.speed.back(), 0.02);
  const std::vector<double>& length = g.strides.length;
  ASSERT_GE(length.size(), 30u);
  EXPECT_LT(length[length.size() / 2], 0.02);
  EXPECT_LT(length.back(), 0.05);
  // A step spans both feet, whose heels' artefacts do not cancel as one heel's do over a stride.
  const std::vector<double>& step = g.strides.step;
  ASSERT_GE(step.size(), 25u);
  EXPECT_LT(step[step.size() / 2], 0.05);
  EXPECT_LT(step.back(), 0.10);
}

// Without the skin artefact (the cameras' noise only): every stride's speed, stride length and
// step length within 2 % of the truth's.
TEST(GaitEventsCli, VirtualGaitStridesWithinTwoPercentWithoutSkinArtefact) {
  vlab::SynthOptions o;
  o.motion = "gait", o.duration = 60, o.seed = 11, o.skin_noise = 0;
  const VirtualGait g = RunVirtualGait("myolive_gait_events_clean", "--skin-noise 0", o);
  EXPECT_TRUE(g.events.missed.empty());
  EXPECT_TRUE(g.events.extra.empty());
  EXPECT_LE(g.events.worst_kinematic, 0.040);
  for (const auto* e : {&g.strides.speed, &g.strides.length, &g.strides.step}) {
    ASSERT_GE(e->size(), 25u);
    EXPECT_LT(e->back(), 0.02);
  }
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
        std::printf("  %.3f %s %s: %s %+.1f ms\n", r.time, r.side.c_str(), r.kind.c_str(), o.source.c_str(),
                    1e3 * (o.time - r.time));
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
