// `myolive synth --motion squat|gait|treadmill|jump|pendulum --duration S --seed N [options] --out DIR`
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <fstream>
#include <iostream>

#include "drivers/replay/forces_file.h"
#include "drivers/replay/kinematics_file.h"
#include "drivers/virtual_lab/motions.h"
#include "drivers/virtual_lab/pendulum.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "myolive/v1/subject.pb.h"
#include "server/app/cli.h"
#include "server/app/offline.h"
#include "server/biomech/inverse_dynamics.h"
#include "server/models/model_loader.h"
#include "storage/export.h"

namespace myolive::app {

namespace {

void WriteJson(const std::string& path, const google::protobuf::Message& msg) {
  std::ofstream f(path);
  f << ToJson(msg, true);
  if (!f) throw std::runtime_error(path + ": write failed");
}

// The 2025 paper's double pendulum (drivers/virtual_lab/pendulum.h) with Table 1's noise.
int WritePendulum(const vlab::SynthOptions& o, const std::string& dir) {
  if (!(o.duration > 0 && o.duration <= 3600)) throw UsageError("duration must be in (0, 3600] s");
  const vlab::PendulumParams p;
  const int n = static_cast<int>(std::floor(o.duration * o.rate)) + 1;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0, 1);
  files::MarkerTable markers;
  markers.rate = o.rate;
  markers.names = {"M1", "M2", "M3", "M4"};
  markers.xyz.resize(n, 12);
  files::TimeSeries truth, forces;
  truth.name = "truth";
  truth.labels = {"x0", "y0", "theta1", "theta2", "x0_u", "y0_u", "theta1_u", "theta2_u",
                  "x0_udot", "y0_udot", "theta1_udot", "theta2_udot", "tau1", "F2x", "F2y", "tau2"};
  truth.data.resize(n, truth.labels.size());
  truth.metadata = {{"model", "double pendulum, 2025 paper section 3 (x forward, y up, plane x-y)"}};
  forces.name = "ground_reactions";
  for (const char* c : {"_ground_force_vx", "_ground_force_vy", "_ground_force_vz", "_ground_force_px",
                        "_ground_force_py", "_ground_force_pz", "_ground_torque_x", "_ground_torque_y",
                        "_ground_torque_z"})
    forces.labels.push_back(std::string("plate1") + c);
  forces.data = Eigen::MatrixXd::Zero(n, 9);
  Eigen::MatrixXd skin = o.noise ? vlab::SkinArtefact(n, 12, o.rate, o.skin_cutoff, o.skin_noise, rng)
                                 : Eigen::MatrixXd::Zero(n, 12);
  for (int f = 0; f < n; ++f) {
    const double t = f / o.rate;
    const vlab::PendulumState s = vlab::PendulumAt(p, t);
    markers.time.push_back(t), truth.time.push_back(t), forces.time.push_back(t);
    for (int i = 0; i < 4; ++i)
      for (int c = 0; c < 3; ++c)
        markers.xyz(f, 3 * i + c) = s.markers[i][c] + skin(f, 3 * i + c) +
                                    (o.noise && c != 1 ? o.camera_noise * normal(rng) : 0);
    truth.data.row(f) << s.z.transpose(), s.zd.transpose(), s.zdd.transpose(), s.T.transpose();
    // The plate at the origin measures F2 and τ2 (about the lab's y), with σ_r on each.
    auto noisy = [&](double v) { return v + (o.noise ? o.plate_noise * normal(rng) : 0.0); };
    const Eigen::Vector3d F(noisy(s.T[1]), 0, noisy(s.T[2])), M(0, noisy(s.T[3]), 0);
    forces.data.row(f).segment<3>(0) = files::ToFileAxes(F, files::UpAxis::kY).transpose();
    forces.data.row(f).segment<3>(6) = files::ToFileAxes(M, files::UpAxis::kY).transpose();
  }
  std::filesystem::create_directories(dir);
  files::WriteTrcFile(dir + "/markers.trc", markers);
  files::WriteStorageFile(dir + "/truth.sto", truth);
  files::WriteStorageFile(dir + "/forces.mot", forces);
  v1::SynthInfo info;
  info.mutable_subject()->set_code("pendulum");
  info.mutable_subject()->set_mass(p.m1 + p.m2);
  info.mutable_subject()->set_model("double pendulum (2025 paper, Table 1)");
  info.set_motion("pendulum");
  info.set_duration(o.duration), info.set_rate(o.rate), info.set_seed(o.seed);
  info.set_camera_noise(o.noise ? o.camera_noise : 0), info.set_skin_noise(o.noise ? o.skin_noise : 0);
  info.set_skin_cutoff(o.skin_cutoff), info.set_plate_noise(o.noise ? o.plate_noise : 0);
  info.set_frames(n);
  WriteJson(dir + "/subject.json", info);
  std::cerr << "synth: " << n << " frames of the double pendulum in " << dir << "\n";
  return 0;
}

// Drops the first n frames of a take (a take that starts mid-motion).
void SkipFrames(int n, vlab::Take* t) {
  n = std::min(n, t->num_frames() - 1);
  if (n <= 0) return;
  const int rest = t->num_frames() - n;
  t->time.erase(t->time.begin(), t->time.begin() + n);
  for (Eigen::MatrixXd* m : {&t->z, &t->zd, &t->zdd, &t->T, &t->plates_true, &t->plates})
    *m = m->bottomRows(rest).eval();
  t->feet.erase(t->feet.begin(), t->feet.begin() + n);
  t->markers.time.erase(t->markers.time.begin(), t->markers.time.begin() + n);
  t->markers.xyz = t->markers.xyz.bottomRows(rest).eval();
  if (!t->labels.empty()) t->labels.erase(t->labels.begin(), t->labels.begin() + n);
}

}  // namespace

int RunSynth(const std::vector<std::string>& argv) {
  const Args a(argv,
               {"--motion", "--duration", "--seed", "--out", "--mass", "--height", "--protocol",
                "--model", "--rate", "--occlusion", "--occlusion-burst", "--occlusion-burst-at",
                "--ghosts", "--camera-noise", "--skin-noise", "--plate-noise", "--wand-offset", "--start"},
               {"--unlabeled", "--no-noise"});
  if (!a.positional.empty()) throw UsageError("unexpected argument '" + a.positional[0] + "'");
  if (!a.has("--motion") || !a.has("--out")) throw UsageError("synth needs --motion and --out");
  vlab::SynthOptions o;
  o.motion = a.get("--motion");
  o.duration = a.number("--duration", 10);
  o.seed = static_cast<uint64_t>(a.integer("--seed", 1, 0));
  o.mass = a.number("--mass", 70);
  o.height = a.number("--height", 0);
  o.rate = a.number("--rate", 100);
  o.occlusion = a.number("--occlusion", 0);
  o.occlusion_burst = a.number("--occlusion-burst", 0);
  o.occlusion_burst_at = a.number("--occlusion-burst-at", -1);
  o.ghosts = static_cast<int>(a.integer("--ghosts", 0, 0, 1000));
  o.camera_noise = a.number("--camera-noise", o.camera_noise * 1e3) * 1e-3;
  o.skin_noise = a.number("--skin-noise", o.skin_noise * 1e3) * 1e-3;
  o.plate_noise = a.number("--plate-noise", o.plate_noise);
  o.wand_offset = a.number("--wand-offset", 0) * 1e-3;
  const double start = a.number("--start", 0);
  if (!(start >= 0 && start < o.duration)) throw UsageError("--start must be in [0, duration)");
  o.unlabeled = a.has("--unlabeled");
  o.noise = !a.has("--no-noise");
  if (o.motion == "pendulum") return WritePendulum(o, a.get("--out"));

  const v1::ModelSpec spec =
      a.has("--model") ? models::LoadModelSpecFile(a.get("--model")) : models::DefaultModelSpec();
  const biomech::Model reference = models::BuildModelWithProtocolArg(spec, a.get("--protocol"));
  vlab::Take take;
  try {
    take = vlab::GenerateTake(reference, o);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const biomech::Model& model = take.model;
  const std::string dir = a.get("--out");
  std::filesystem::create_directories(dir);
  // The static trial: the reference pose the take holds first, the same subject and marker
  // placement, labeled, with the cameras' noise but no skin artefact (soft tissue at rest is
  // where the markers were placed; the artefact is the movement's).
  if (!o.unlabeled && o.duration >= vlab::kHoldEnd) {
    vlab::SynthOptions so = o;
    so.duration = vlab::kHoldEnd;
    so.skin_noise = 0, so.occlusion = 0, so.occlusion_burst = 0, so.ghosts = 0;
    files::WriteTrcFile(dir + "/static.trc", vlab::GenerateTake(reference, so).markers);
  }
  if (start > 0) SkipFrames(static_cast<int>(std::lround(start * o.rate)), &take);

  files::WriteTrcFile(dir + "/markers.trc", take.markers);
  std::vector<std::vector<biomech::PlateSample>> plates;
  for (int f = 0; f < take.num_frames(); ++f) plates.push_back(vlab::PlateSamples(take.plates, f));
  files::WriteStorageFile(dir + "/forces.mot",
                          replay::PlateForcesToStorage(model, take.time, plates));
  // The same plates summed per foot as the truth places the feet, in OpenSim's per-foot naming.
  {
    std::vector<std::array<biomech::PlateSample, 2>> feet(take.num_frames());
    for (int f = 0; f < take.num_frames(); ++f)
      for (int p = 0; p < static_cast<int>(plates[f].size()); ++p)
        for (int s = 0; s < 2; ++s)
          if (take.feet[f][s].plate == p) {
            feet[f][s].f_W += plates[f][p].f_W;
            feet[f][s].n_WO += plates[f][p].n_WO + model.force_plates[p].origin.cross(plates[f][p].f_W);
            break;  // a plate under both feet goes to the first
          }
    files::WriteStorageFile(dir + "/forces_per_foot.mot", replay::FootLoadsToStorage(take.time, feet));
  }
  // The same markers and plates as a C3D (lab z-up, mm), for C3D tools and `process` alike.
  std::vector<storage::ExportNames::Plate> geometry;
  for (const biomech::ForcePlate& p : model.force_plates) {
    const biomech::PlateFrame f = biomech::CalcPlateFrame(p);
    geometry.push_back({p.corners, p.origin, f.center_W, f.R_WP});
  }
  {
    std::vector<files::C3dEvent> events;  // the feet's true contacts, as Vicon labels gait events
    for (const vlab::ContactEvent& e : take.events)
      events.push_back({e.side == 0 ? "Right" : "Left", e.strike ? "Foot Strike" : "Foot Off", e.time});
    const std::string c3d = storage::TakeToC3d(take.markers, geometry, take.plates, events);
    std::ofstream(dir + "/markers.c3d", std::ios::binary).write(c3d.data(), static_cast<std::streamsize>(c3d.size()));
  }

  // Truth: z, ż, z̈, T and the ground reaction under each foot (myolive's z-up axes).
  files::TimeSeries truth = replay::KinematicsToStorage(model, take.time, take.z, take.zd, take.zdd);
  truth.name = "truth";
  for (const auto& n : biomech::EffortNames(model)) truth.labels.push_back(n);
  const int nf = 2 * 8;
  for (int s = 0; s < 2; ++s) {
    const std::string foot = model.bodies[model.feet[s]].name;
    for (const char* c : {"_force_x", "_force_y", "_force_z", "_cop_x", "_cop_y", "_cop_z",
                          "_free_moment", "_plate"})
      truth.labels.push_back(foot + c);
  }
  Eigen::MatrixXd extra(take.num_frames(), take.T.cols() + nf);
  for (int f = 0; f < take.num_frames(); ++f) {
    extra.row(f).head(take.T.cols()) = take.T.row(f);
    for (int s = 0; s < 2; ++s) {
      const vlab::FootTruth& ft = take.feet[f][s];
      extra.row(f).segment(take.T.cols() + 8 * s, 8) << ft.force.transpose(), ft.cop.transpose(),
          ft.free_moment, ft.plate + 1;
    }
  }
  Eigen::MatrixXd all(take.num_frames(), truth.data.cols() + extra.cols());
  all << truth.data, extra;
  truth.data = all;
  truth.metadata.push_back({"foot_plate", "1-based index of the plate under the foot, 0: none"});
  files::WriteStorageFile(dir + "/truth.sto", truth);
  {
    std::ofstream f(dir + "/truth_events.csv");
    f << "time,side,event\n";
    char line[64];
    for (const vlab::ContactEvent& e : take.events) {
      std::snprintf(line, sizeof line, "%.6f,%s,%s\n", e.time, e.side == 0 ? "Right" : "Left",
                    e.strike ? "Foot Strike" : "Foot Off");
      f << line;
    }
  }

  if (o.unlabeled) {
    std::ofstream f(dir + "/labels.csv");
    f << "frame,time";
    for (const auto& n : take.markers.names) f << "," << n;
    f << "\n";
    for (int r = 0; r < take.num_frames(); ++r) {
      f << r + 1 << "," << take.time[r];
      for (const auto& l : take.labels[r]) f << "," << l;
      f << "\n";
    }
  }
  v1::SynthInfo info;
  v1::Subject* subject = info.mutable_subject();
  subject->set_code("synth-" + std::to_string(o.seed));
  subject->set_mass(take.mass);
  subject->set_height(take.height);
  for (int i = 0; i < model.k.size(); ++i) subject->add_scale_factors(model.k[i]);
  subject->set_model(model.name + " " + model.version);
  subject->set_protocol(model.protocol);
  info.set_motion(o.motion);
  info.set_duration(o.duration);
  info.set_rate(o.rate);
  info.set_seed(o.seed);
  info.set_camera_noise(o.noise ? o.camera_noise : 0);
  info.set_skin_noise(o.noise ? o.skin_noise : 0);
  info.set_skin_cutoff(o.skin_cutoff);
  info.set_plate_noise(o.noise ? o.plate_noise : 0);
  info.set_occlusion(o.occlusion);
  info.set_occlusion_burst(o.occlusion_burst);
  info.set_occlusion_burst_at(o.occlusion_burst > 0 ? (o.occlusion_burst_at >= 0
                                                           ? o.occlusion_burst_at
                                                           : 0.5 * o.duration)
                                                    : 0);
  info.set_ghosts(o.ghosts);
  info.set_unlabeled(o.unlabeled);
  info.set_frames(take.num_frames());
  WriteJson(dir + "/subject.json", info);
  std::cerr << "synth: " << take.num_frames() << " frames of " << o.motion << " ("
            << model.num_markers() << " markers, " << model.force_plates.size() << " plates) in "
            << dir << "\n";
  return 0;
}

}  // namespace myolive::app
