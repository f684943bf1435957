// `myolive process --markers FILE [--forces FILE] [--static FILE] [--mass KG]
//   [--protocol NAME|FILE] [--filter ekf-k|reference|ekf-d] [--ekf-d-lag FRAMES] [--unlabeled]
//   [--subject FILE] [--belt-velocity VX,VY[,VZ]] --out DIR
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <cmath>

#include "drivers/replay/c3d_trial.h"
#include "drivers/replay/forces_file.h"
#include "drivers/replay/kinematics_file.h"
#include "server/app/cli.h"
#include "server/app/offline.h"
#include "server/app/subject_file.h"
#include "server/biomech/body_parameters.h"
#include "server/pipeline/calibration.h"
#include "server/biomech/butterworth.h"
#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/force_plates.h"
#include "server/biomech/muscle_analysis.h"
#include "server/biomech/observability.h"
#include "server/models/model_loader.h"

namespace myolive::app {

namespace {

// The calibration's pose priors (rad, per joint angle): a static trial's known pose, and the
// looser one of a walking take's first frames (axial rotation and ab/adduction only).
constexpr double kStaticJointPrior = 0.1;
constexpr double kWalkJointPrior = 0.2;

// Frames from a TRC: labeled (columns matched to the protocol by name) or unlabeled (every
// column a point, order shuffled per frame so that nothing depends on it).
// "VX,VY[,VZ]" (m/s, lab axes: the belts' surface, e.g. -1.2,0 for belts running back along x).
Eigen::Vector3d BeltVelocity(const std::string& text) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  std::stringstream ss(text);
  std::string part;
  int i = 0;
  while (std::getline(ss, part, ',')) {
    size_t used = 0;
    double x = NAN;
    try {
      x = std::stod(part, &used);
    } catch (const std::exception&) {
    }
    if (i == 3 || used != part.size() || !std::isfinite(x) || std::abs(x) > 10)
      throw UsageError("--belt-velocity takes VX,VY[,VZ] in m/s (|v| ≤ 10), not '" + text + "'");
    v[i++] = x;
  }
  if (i < 2) throw UsageError("--belt-velocity takes VX,VY[,VZ] in m/s, not '" + text + "'");
  return v;
}

// `truth` (unlabeled): per frame, each point's marker by the file's column names (−1: none).
std::vector<InputFrame> FramesFromTrc(const files::MarkerTable& t, const biomech::Model& model,
                                      bool unlabeled, uint64_t seed, const std::string& source,
                                      std::vector<std::vector<int>>* truth = nullptr) {
  std::vector<InputFrame> frames(t.num_frames());
  std::vector<int> column(model.num_markers(), -1);
  int matched = 0;
  for (int i = 0; i < model.num_markers(); ++i)
    for (int c = 0; c < t.num_markers(); ++c)
      if (t.names[c] == model.markers[i].name) column[i] = c, ++matched;
  if (!unlabeled && matched == 0)
    throw UsageError(source + ": no column is named like a marker of protocol '" + model.protocol +
                     "'; pass --unlabeled or another --protocol");
  if (!unlabeled && matched < model.num_markers())
    std::cerr << "process: " << source << ": " << model.num_markers() - matched << " of "
              << model.num_markers() << " protocol markers have no column (treated as lost)\n";
  std::mt19937_64 rng(seed);
  std::vector<int> order(t.num_markers()), marker_of_column(t.num_markers(), -1);
  for (int i = 0; i < model.num_markers(); ++i)
    if (column[i] >= 0) marker_of_column[column[i]] = i;
  if (truth) truth->assign(t.num_frames(), {});
  for (int f = 0; f < t.num_frames(); ++f) {
    InputFrame& in = frames[f];
    in.time = t.time[f];
    if (unlabeled) {
      for (int c = 0; c < t.num_markers(); ++c) order[c] = c;
      std::shuffle(order.begin(), order.end(), rng);
      in.points.resize(3, t.num_markers());
      for (int c = 0; c < t.num_markers(); ++c)
        in.points.col(c) = t.xyz.row(f).segment<3>(3 * order[c]).transpose();
      if (truth)
        for (int c = 0; c < t.num_markers(); ++c) (*truth)[f].push_back(marker_of_column[order[c]]);
    } else {
      in.points.setConstant(3, model.num_markers(), NAN);
      for (int i = 0; i < model.num_markers(); ++i)
        if (column[i] >= 0) in.points.col(i) = t.xyz.row(f).segment<3>(3 * column[i]).transpose();
    }
  }
  return frames;
}

bool IsC3d(const std::string& path) { return files::LowerExtension(path) == ".c3d"; }

// A labeled recording's protocol is the protocol's markers it has: the others (a lab's variant:
// SACR instead of RPSI and LPSI, no heel markers) are left out of the model, not lost forever.
void DropMarkersWithoutColumn(const files::MarkerTable& t, const std::string& source, biomech::Model* model) {
  std::string dropped;
  for (int i = model->num_markers() - 1; i >= 0; --i)
    if (std::find(t.names.begin(), t.names.end(), model->markers[i].name) == t.names.end()) {
      dropped = model->markers[i].name + (dropped.empty() ? "" : ", ") + dropped;
      model->markers.erase(model->markers.begin() + i);
    }
  if (model->num_markers() == 0)
    throw UsageError(source + ": no column is named like a marker of protocol '" + model->protocol +
                     "'; pass --unlabeled or another --protocol");
  if (!dropped.empty())
    std::cerr << "process: " << source << ": protocol markers without a column, left out: " << dropped << "\n";
}

files::UpAxis Up(const Args& a, const std::string& k);

// A TRC, or a C3D with its force plates (in trial->plates / samples when given).
files::MarkerTable ReadMarkers(const std::string& path, const Args& a, const biomech::Model& model,
                               replay::C3dTrial* trial = nullptr) {
  if (!IsC3d(path)) return files::ReadTrcFile(path, Up(a, "--up"));
  replay::C3dTrial t = replay::ToTrial(files::ReadC3dFile(path));
  files::MarkerTable markers = replay::CameraPoints(t.markers, model);
  std::cerr << "process: " << path << ": " << markers.num_markers() << " camera points of "
            << t.markers.num_markers() << ", " << t.plates.size() << " force plates\n";
  if (trial) *trial = std::move(t);
  return markers;
}

files::UpAxis Up(const Args& a, const std::string& k) {
  const std::string v = a.get(k, "y");
  if (v != "y" && v != "z") throw UsageError(k + " takes y or z");
  return v == "y" ? files::UpAxis::kY : files::UpAxis::kZ;
}

// Body mass from the plates, where one foot stands on them and the other swings (its lowest
// marker 3 cm above its lowest over the take, no load on it): m = Σ F_z / Σ (g + z̈), z̈ the
// pelvis's vertical acceleration standing in for the centre of mass's. 0 when fewer than 10 such
// frames.
double MassFromPlates(const biomech::Model& model, const OfflineOutput& out, int* frames) {
  *frames = 0;
  const int pz = model.FindDof("pelvis_tz").value;
  if (model.feet.size() != 2 || pz < 0 || out.z.rows() == 0) return 0;
  biomech::KinematicsWorkspace kin(model);
  const int n = static_cast<int>(out.z.rows());
  Eigen::MatrixXd low(n, 2);  // lowest marker of each foot (and its toes) per frame
  for (int i = 0; i < n; ++i) {
    biomech::CalcBodyPoses(model, out.z.row(i).transpose(), &kin);
    biomech::CalcMarkerPositions(model, &kin);
    for (int s = 0; s < 2; ++s) {
      low(i, s) = INFINITY;
      for (int m = 0; m < model.num_markers(); ++m) {
        const int b = model.markers[m].body;
        if (b == model.feet[s] || model.bodies[b].parent == model.feet[s]) low(i, s) = std::min(low(i, s), kin.m[3 * m + 2]);
      }
    }
  }
  double force = 0, accel = 0;
  for (int i = 0; i < n; ++i)
    for (int s = 0; s < 2; ++s) {
      const double fz = out.feet(i, 6 * s + 2), other = out.feet(i, 6 * (1 - s) + 2);
      if (fz > 50 && std::abs(other) < 5 && low(i, 1 - s) > low.col(1 - s).minCoeff() + 0.03) {
        force += fz, accel += -model.gravity.z() + out.zdd(i, pz);
        ++*frames;
      }
    }
  return *frames >= 10 && accel > 0 ? force / accel : 0;
}

// The paper's offline reference (§3.2): second-order EKF positions, forward–backward
// second-order Butterworth at 20 Hz, then central differences. Recomputes z, ż, z̈ and T.
void ApplyReference(const biomech::Model& model, const std::vector<InputFrame>& frames, double mass,
                    biomech::MomentFrame moment_frame, OfflineOutput* out) {
  const int n = static_cast<int>(out->time.size());
  if (n < 5) return;
  const double dt = (out->time.back() - out->time.front()) / (n - 1);
  biomech::FilterForwardBackward(biomech::ButterworthLowPass(20.0, 1.0 / dt), out->z);
  out->zd.setZero(n, model.num_dofs), out->zdd.setZero(n, model.num_dofs);
  for (int i = 1; i + 1 < n; ++i) {
    const double h = out->time[i + 1] - out->time[i - 1];
    out->zd.row(i) = (out->z.row(i + 1) - out->z.row(i - 1)) / h;
    out->zdd.row(i) = 4 * (out->z.row(i + 1) - 2 * out->z.row(i) + out->z.row(i - 1)) / (h * h);
  }
  out->zd.row(0) = out->zd.row(1), out->zd.row(n - 1) = out->zd.row(n - 2);
  out->zdd.row(0) = out->zdd.row(1), out->zdd.row(n - 1) = out->zdd.row(n - 2);
  biomech::KinematicsWorkspace kin(model);
  biomech::DynamicsWorkspace dyn(model);
  biomech::MuscleAnalysis muscles(model);
  biomech::PlateAssignment a;
  // The clinical variables again, from the recomputed kinematics and efforts.
  std::optional<biomech::ClinicalModel> clinical;
  if (out->clinical.rows() == n) {
    clinical = biomech::MakeClinicalModel(model);
    clinical->moment_frame = moment_frame;
  }
  Eigen::VectorXd row(biomech::kClinicalCount);
  size_t f = 0;
  for (int i = 0; i < n; ++i) {
    while (f < frames.size() && frames[f].time < out->time[i]) ++f;
    const bool plates = f < frames.size();
    biomech::SolveInverseDynamicsWithPlates(
        model, out->z.row(i).transpose(), out->zd.row(i).transpose(), out->zdd.row(i).transpose(),
        plates ? frames[f].plates.data() : nullptr,
        plates ? static_cast<int>(frames[f].plates.size()) : 0, &kin, &dyn, &a);
    out->T.row(i) = dyn.T;
    muscles.Run(model, kin, dyn);
    StoreMuscles(muscles, i, out);
    if (clinical) {
      biomech::CalcClinical(model, *clinical, kin, &dyn, mass, row);
      out->clinical.row(i) = row.transpose();
    }
  }
}

}  // namespace

int RunProcess(const std::vector<std::string>& argv) {
  const Args a(argv,
               {"--markers", "--forces", "--static", "--mass", "--protocol", "--filter", "--out",
                "--subject", "--model", "--seed", "--up", "--forces-up", "--external-loads", "--moment-frame",
                "--belt-velocity", "--ekf-d-lag"},
               {"--unlabeled"});
  if (!a.positional.empty()) throw UsageError("unexpected argument '" + a.positional[0] + "'");
  if (!a.has("--markers") || !a.has("--out")) throw UsageError("process needs --markers and --out");
  const std::string filter = a.get("--filter", "ekf-k");
  if (filter != "ekf-k" && filter != "reference" && filter != "ekf-d")
    throw UsageError("--filter takes ekf-k, reference or ekf-d");
  const bool unlabeled = a.has("--unlabeled");
  const uint64_t seed = static_cast<uint64_t>(a.integer("--seed", 1, 0));
  const v1::ModelSpec spec =
      a.has("--model") ? models::LoadModelSpecFile(a.get("--model")) : models::DefaultModelSpec();
  biomech::Model reference = models::BuildModelWithProtocolArg(spec, a.get("--protocol"));
  // The recording first: a C3D brings its force plates, which replace the model's when no
  // --forces file is given.
  replay::C3dTrial c3d;
  const files::MarkerTable markers = ReadMarkers(a.get("--markers"), a, reference, &c3d);
  if (!unlabeled && !a.has("--subject")) DropMarkersWithoutColumn(markers, a.get("--markers"), &reference);
  const bool c3d_plates = IsC3d(a.get("--markers")) && !a.has("--forces") && !c3d.plates.empty();
  if (c3d_plates) reference.force_plates = c3d.plates;
  if (a.has("--external-loads") && !a.has("--forces")) throw UsageError("--external-loads needs --forces");
  // Forces: the model's plates by name, or OpenSim's per-foot loads (applied to their feet).
  std::optional<replay::PlateForces> forces;
  if (a.has("--forces")) {
    const files::TimeSeries mot = files::ReadStorageFile(a.get("--forces"));
    if (!a.has("--external-loads") && replay::HasPlateColumns(reference, mot)) {
      forces = replay::PlateForcesFromStorage(reference, mot, Up(a, "--forces-up"));
    } else {
      replay::GroundLoads loads =
          replay::GroundLoadsFromStorage(reference, mot, Up(a, "--forces-up"), a.get("--external-loads"));
      std::cerr << "process: " << a.get("--forces") << ": " << loads.plates.size() << " ground loads (";
      for (size_t i = 0; i < loads.plates.size(); ++i)
        std::cerr << (i ? ", " : "") << loads.plates[i].name << " on "
                  << (loads.plates[i].foot >= 0 ? reference.bodies[reference.feet[loads.plates[i].foot]].name
                                                : std::string("the nearest foot"));
      std::cerr << ")\n";
      reference.force_plates = std::move(loads.plates);
      forces = std::move(loads.forces);
    }
  }

  pipeline::TrackerOptions opt;
  opt.anatomical_joint_centres = true;
  const std::string moment_frame = a.get("--moment-frame", "distal");
  if (moment_frame == "proximal") opt.moment_frame = biomech::MomentFrame::kProximal;
  else if (moment_frame == "global") opt.moment_frame = biomech::MomentFrame::kGlobal;
  else if (moment_frame == "jcs") opt.moment_frame = biomech::MomentFrame::kJcs;
  else if (moment_frame != "distal") throw UsageError("--moment-frame takes distal, proximal, global or jcs");
  opt.measurements = replay::PlugInGaitMeasurements(c3d);  // the static's, when it has them
  // --mass KG, or --mass plates: estimated from the plates even where the file has a mass.
  const bool mass_from_plates = a.get("--mass") == "plates";
  opt.subject_mass = mass_from_plates ? 0 : a.number("--mass", 0);
  std::string mass_source = a.has("--mass") && !mass_from_plates ? "--mass" : "";
  if (!a.has("--mass") && c3d.body_mass > 0 && !a.has("--subject")) {
    opt.subject_mass = c3d.body_mass;
    mass_source = "C3D PROCESSING:Bodymass";
    std::cerr << "process: body mass " << c3d.body_mass << " kg from " << a.get("--markers") << "\n";
  }
  if (filter == "ekf-d") {
    if (!a.has("--forces") && !c3d_plates) throw UsageError("--filter ekf-d needs force plates (--forces or a C3D's)");
    opt.filter = pipeline::TrackerFilter::kEkfD;
    opt.rate = markers.rate;
    opt.ekf_d_threads = 2;  // offline: both cores
    opt.ekf_d_lag = static_cast<int>(a.integer("--ekf-d-lag", opt.ekf_d_lag, 0, 50));
    // The EKF-D models the whole body: a marker set that leaves segments beyond the toes
    // unobserved (a lower-body protocol's trunk, arms, head) leaves their dynamics to the priors.
    std::vector<std::string> unobserved;
    for (int j : biomech::FindUnobservedDofs(reference))
      if (reference.dof_names[j].rfind("toes", 0) != 0) unobserved.push_back(reference.dof_names[j]);
    if (!unobserved.empty()) {
      std::string some;
      for (size_t i = 0; i < std::min<size_t>(4, unobserved.size()); ++i) some += (i ? ", " : "") + unobserved[i];
      std::cerr << "process: warning: protocol '" << reference.protocol << "' leaves " << unobserved.size()
                << " coordinates unobserved (" << some << (unobserved.size() > 4 ? ", …" : "")
                << "): the EKF-D's whole-body dynamics there come from its priors, and its hip and knee "
                   "moments follow inverse dynamics of the observed legs less closely (docs/ekf-d.md)\n";
    }
  }
  if (filter == "reference") {
    opt.ekf.order = 2;
    opt.ekf.sigma_m2 = 1e-6;
    opt.ekf.sigma_w2 = 1;
    opt.reboot_nis = INFINITY;  // the tight σ_m makes every innovation "large" by design
  }
  // Calibration: a stored subject, or a static trial.
  std::optional<biomech::Model> calibrated;
  std::vector<v1::SegmentCalibration> calibration;
  if (a.has("--subject")) {
    const v1::Subject subject = LoadSubjectFile(a.get("--subject"));
    calibrated = reference;
    ApplySubject(subject, &*calibrated);
    if (!a.has("--mass")) opt.subject_mass = subject.mass(), mass_source = "subject";
    if (mass_from_plates) throw UsageError("--mass plates and --subject: the subject's mass is stored");
  }
  if (a.has("--static")) {
    replay::C3dTrial static_c3d;
    const files::MarkerTable st = ReadMarkers(a.get("--static"), a, reference, &static_c3d);
    if (!static_c3d.processing.empty()) opt.measurements = replay::PlugInGaitMeasurements(static_c3d);
    // A static trial is used labeled when its columns carry the protocol's names (it is
    // recorded for calibration, usually labeled, and its pose need not be the reference one).
    bool static_labeled = false;
    for (const auto& n : st.names) static_labeled |= reference.FindMarker(n).value >= 0;
    const auto frames = FramesFromTrc(st, reference, !static_labeled, seed, a.get("--static"));
    // The static pose is known (standing, knees straight, feet forward): a strong prior on
    // the leg joints' rotations while scaling; wand markers are placed once the pose is settled.
    pipeline::TrackerOptions static_opt = opt;
    static_opt.filter = pipeline::TrackerFilter::kEkfK;  // calibration only
    static_opt.scaling.joint_prior_sigma.setConstant(kStaticJointPrior);
    pipeline::Tracker tracker(reference, static_opt, calibrated ? &*calibrated : nullptr);
    bool ok = false;
    for (const InputFrame& f : frames)
      if (tracker.Step(f.time, f.points, static_labeled, {}).initialized) {
        ok = true;
        break;
      }
    if (!ok)
      throw std::runtime_error(
          a.get("--static") + ": labeling and scaling failed on every frame (last: " +
          biomech::ToString(tracker.last_scaling().status) + ", rms " +
          std::to_string(tracker.last_scaling().rms * 1e3) + " mm, worst marker " +
          std::to_string(tracker.last_scaling().worst_marker * 1e3) + " mm)");
    calibrated = tracker.model();
    std::cerr << "process: static trial scaled (rms " << tracker.last_scaling().rms * 1e3
              << " mm; anatomical joint centres " << tracker.last_scaling().joint_centre_rms * 1e3 << " mm)\n";
    calibration = pipeline::DescribeCalibration(reference, tracker.last_scaling(), tracker.last_fit(), true);
    pipeline::RequireCalibrated(calibration, reference);
    for (const v1::SegmentCalibration& c : calibration)
      std::cerr << "process:   " << c.body() << ": " << c.markers() << " markers, residual "
                << c.residual_rms() * 1e3 << " mm, pose from " << c.determined_by() << "\n";
  } else if (!calibrated && !unlabeled) {
    // A labeled take calibrates on its first frames, mid-walk perhaps: the axial rotations and
    // ab/adductions keep near neutral where markers leave them free, and the wands place the
    // knee and ankle centres as Plug-in Gait would.
    opt.scaling.joint_prior_sigma << kWalkJointPrior, 0, kWalkJointPrior;
    opt.measurements.wand_plane = true;
  }
  std::vector<std::vector<int>> truth;  // --unlabeled: the file's labels, to check ours against
  std::vector<InputFrame> frames = FramesFromTrc(markers, reference, unlabeled, seed, a.get("--markers"), &truth);
  v1::LabelCheck check;
  bool checked_a_frame = false;
  // Our labels of each tracked frame's points (the frame lists its finite points in column order)
  // against the file's names.
  auto check_labels = [&](const v1::Frame& fr) {
    if (fr.state() != v1::TRACKING || fr.number() >= truth.size()) return;
    if (!checked_a_frame) check.set_first_tracked_time(fr.time()), checked_a_frame = true;
    const Eigen::Matrix3Xd& pts = frames[fr.number()].points;
    for (int c = 0, k = 0; c < pts.cols() && k < fr.point_labels_size(); ++c) {
      if (!pts.col(c).allFinite()) continue;
      const int ours = fr.point_labels(k++), file = truth[fr.number()][c];
      if (file >= 0) check.set_marker_frames(check.marker_frames() + 1);
      if (file >= 0 && ours == file) check.set_agreeing(check.agreeing() + 1);
      else if (ours >= 0) check.set_wrong(check.wrong() + 1);
      else if (file >= 0) check.set_unlabeled(check.unlabeled() + 1);
    }
  };
  std::function<void(const v1::Frame&)> on_frame;
  if (unlabeled) on_frame = check_labels;
  if (c3d_plates)
    for (size_t f = 0; f < frames.size(); ++f) frames[f].plates = c3d.samples[f];
  if (forces)
    for (InputFrame& f : frames) forces->At(f.time, &f.plates);
  if (a.has("--belt-velocity")) {  // a treadmill: the gait measured in its belts' frame
    const Eigen::Vector3d v = BeltVelocity(a.get("--belt-velocity"));
    for (InputFrame& f : frames) f.ground_velocity = v;
  }
  OfflineOutput out = RunOffline(reference, opt, frames, !unlabeled, calibrated ? &*calibrated : nullptr, on_frame);
  if (mass_source.empty() && (forces || c3d_plates) && out.summary.tracked_frames() > 0) {
    // No mass given or stored: estimated from the plates, then the take run again with it.
    biomech::Model scaled = calibrated ? *calibrated : reference;
    if (!calibrated) {
      Eigen::VectorXd k(scaled.num_scale_factors);
      for (int i = 0; i < k.size(); ++i) k[i] = out.summary.scale_factors(i);
      biomech::ApplyScaleFactors(k, &scaled);
    }
    int n = 0;
    const double m = MassFromPlates(scaled, out, &n);
    if (m > 20 && m < 300) {
      std::cerr << "process: body mass " << m << " kg estimated from the plates (" << n
                << " frames of single support on a plate); --mass sets it\n";
      opt.subject_mass = m;
      mass_source = "force plates (" + std::to_string(n) + " frames of single support on a plate)";
      if (calibrated) biomech::ScaleBodySegmentParameters(m, &*calibrated);
      check.Clear(), checked_a_frame = false;
      out = RunOffline(reference, opt, frames, !unlabeled, calibrated ? &*calibrated : nullptr, on_frame);
    } else {
      std::cerr << "process: no body mass given, and the plates do not tell it (" << n
                << " frames of single support on a plate): the model's is used; --mass sets it\n";
    }
  }
  for (const auto& c : calibration) *out.summary.add_calibration() = c;
  if (unlabeled && check.marker_frames() > 0) {
    *out.summary.mutable_label_check() = check;
    std::cerr << "process: labels against the file's: " << check.agreeing() << " of " << check.marker_frames()
              << " marker-frames agree (" << 100.0 * check.agreeing() / check.marker_frames() << " %), "
              << check.wrong() << " wrong, " << check.unlabeled() << " unlabeled; tracked from "
              << check.first_tracked_time() << " s\n";
  }
  out.summary.set_body_mass(opt.subject_mass > 0 ? opt.subject_mass : biomech::TotalMass(reference));
  out.summary.set_body_mass_source(mass_source.empty() ? "model (no --mass, subject or C3D body mass)" : mass_source);
  // The scaled model the run ended with, for the outputs' names and the reference's dynamics.
  biomech::Model model = calibrated ? *calibrated : reference;
  if (!calibrated && out.summary.scale_factors_size() == model.num_scale_factors) {
    Eigen::VectorXd k(model.num_scale_factors);
    for (int i = 0; i < k.size(); ++i) k[i] = out.summary.scale_factors(i);
    biomech::ApplyScaleFactors(k, &model);
  }
  if (filter == "reference") ApplyReference(model, frames, opt.subject_mass, opt.moment_frame, &out);
  if (filter == "ekf-d")
    std::cerr << "process: EKF-D started " << out.summary.ekf_d_starts() << " time(s), "
              << out.summary.timings().at("ekf_d").median_us() / 1e3 << " ms per frame (median)\n";


  const std::string dir = a.get("--out");
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/summary.json") << ToJson(out.summary, true) << "\n";
  if (out.summary.tracked_frames() == 0)
    throw std::runtime_error(a.get("--markers") + ": no frame could be tracked: " + out.failure +
                             " (summary in " + dir + "/summary.json)");
  files::WriteStorageFile(dir + "/kinematics.mot",
                          replay::KinematicsToStorage(model, out.time, out.z, out.zd, out.zdd));
  if (a.has("--forces") || c3d_plates) {
    files::TimeSeries t;
    t.name = "torques";
    t.time = out.time;
    t.labels = biomech::EffortNames(model);
    t.data = out.T;
    t.metadata = {{"units", "N*m (joint moments, parent axes); residual force N and moment N*m"}};
    files::WriteStorageFile(dir + "/torques.sto", t);
    files::TimeSeries g;
    g.name = "ground_reactions_per_foot";
    g.time = out.time;
    for (int s = 0; s < 2 && s < static_cast<int>(model.feet.size()); ++s)
      for (const char* c : {"_force_x", "_force_y", "_force_z", "_moment_x", "_moment_y", "_moment_z"})
        g.labels.push_back(model.bodies[model.feet[s]].name + c);
    const int nf = std::min(2, static_cast<int>(model.feet.size()));
    for (int s = 0; s < nf; ++s) g.labels.push_back(model.bodies[model.feet[s]].name + "_estimated");
    g.data.resize(out.feet.rows(), 7 * nf);
    g.data << out.feet.leftCols(6 * nf), out.feet_estimated.leftCols(nf);
    g.metadata = {{"units", "N; N*m about the foot's centre of gravity; z-up world axes; *_estimated: 1 where the "
                            "reaction is the EKF-D's estimate (on the ground beside the plates), 0 measured or in the air"}};
    files::WriteStorageFile(dir + "/grf.sto", g);
    WriteMuscleFiles(model, out, dir);
  }
  WriteClinicalFile(out, dir, opt.moment_frame);
  WriteEventsFile(out, dir);
  WriteGaitFiles(out, dir);
  std::cerr << "process: " << out.summary.tracked_frames() << " of " << out.summary.frames()
            << " frames tracked, " << out.summary.reboots() << " reboots; " << dir << "\n";
  if (out.summary.plausibility() != "plausible")
    std::cerr << "process: WARNING: implausible results: " << out.summary.plausibility() << "\n";
  return 0;
}

}  // namespace myolive::app
