#include "server/app/offline.h"

#include <google/protobuf/util/json_util.h>

#include "server/biomech/body_parameters.h"
#include "storage/opensim_files.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

namespace myolive::app {

v1::StageTiming Timing(std::vector<double> v) {
  v1::StageTiming t;
  t.set_samples(v.size());
  if (v.empty()) return t;
  std::sort(v.begin(), v.end());
  t.set_median_us(v[v.size() / 2]);
  t.set_p99_us(v[std::min(v.size() - 1, static_cast<size_t>(0.99 * v.size()))]);
  return t;
}

std::string ToJson(const google::protobuf::Message& m, bool pretty) {
  google::protobuf::util::JsonPrintOptions opt;
  opt.add_whitespace = pretty;
  opt.preserve_proto_field_names = true;
  opt.always_print_primitive_fields = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(m, &out, opt);
  return out;
}

void StoreMuscles(const biomech::MuscleAnalysis& muscles, int i, OfflineOutput* out) {
  out->activations.row(i) = muscles.activations();
  for (size_t j = 0; j < muscles.reactions().size(); ++j)
    out->reactions.row(i).segment<6>(6 * j) << muscles.reactions()[j].force_B.transpose(),
        muscles.reactions()[j].moment_B.transpose();
}

void WriteMuscleFiles(const biomech::Model& model, const OfflineOutput& out, const std::string& dir) {
  if (model.num_muscles() == 0) return;
  files::TimeSeries a;
  a.name = "muscle_activations";
  a.time = out.time;
  for (const auto& m : model.muscles) a.labels.push_back(m.name);
  a.data = out.activations;
  a.metadata = {{"units", "F/F0 (static optimization, 2023 paper Eq. 22)"}};
  files::WriteStorageFile(dir + "/muscles.sto", a);
  files::TimeSeries r;
  r.name = "joint_reactions";
  r.time = out.time;
  const std::vector<int> bodies = biomech::ReactionBodies(model);
  const double weight = biomech::TotalMass(model) * model.gravity.norm();
  for (const char* unit : {"", "_bw"})
    for (int b : bodies)
      for (const char* c : {"_fx", "_fy", "_fz", "_mx", "_my", "_mz"})
        r.labels.push_back(model.bodies[b].joint_name + "_on_" + model.bodies[b].name + c + unit);
  r.data.resize(out.reactions.rows(), 2 * out.reactions.cols());
  r.data << out.reactions, out.reactions / weight;
  r.metadata = {{"units", "N and N*m on the child about the joint centre, child axes; _bw: per body "
                          "weight (" + std::to_string(weight) + " N; moments per body weight, m)"}};
  files::WriteStorageFile(dir + "/reactions.sto", r);
}

void WriteClinicalFile(const OfflineOutput& out, const std::string& dir, biomech::MomentFrame frame) {
  if (out.clinical.size() == 0) return;
  const char* axes = frame == biomech::MomentFrame::kDistal     ? "in the distal segment's anatomical axes"
                     : frame == biomech::MomentFrame::kProximal ? "in the proximal segment's anatomical axes"
                     : frame == biomech::MomentFrame::kGlobal   ? "in the progression frame's axes"
                                                                : "projected on the joint coordinate system's axes";
  files::TimeSeries c;
  c.name = "clinical";
  c.time = out.time;
  c.labels = biomech::ClinicalNames();
  c.data = out.clinical;
  c.metadata = {{"units", "deg (angles), N*m/kg (moments), W/kg (powers)"},
                {"convention", "Plug-in Gait: angles of the distal segment to the proximal (YXZ Cardan; "
                               "ankle YZX), pelvis and foot progression to the progression frame; flexion, "
                               "adduction, internal rotation, dorsiflexion, anterior tilt, obliquity up +"},
                {"moment_frame", std::string("internal moments on the distal segment about the joint centre, ") +
                                     axes + " (X sagittal: hip and knee extensor, ankle plantarflexor +; Y "
                                     "abductor +; Z external rotator +)"},
                {"power", "moment . relative angular velocity, generation +"}};
  files::WriteStorageFile(dir + "/clinical.sto", c);
}

OfflineOutput RunOffline(const biomech::Model& reference, const pipeline::TrackerOptions& options,
                         const std::vector<InputFrame>& frames, bool labeled,
                         const biomech::Model* calibrated) {
  pipeline::Tracker tracker(reference, options, calibrated);
  OfflineOutput out;
  v1::ProcessSummary& s = out.summary;
  const int nz = reference.num_dofs;
  std::vector<Eigen::VectorXd> z, zd, zdd, T, feet;
  std::vector<double> label_us, ekf_us, id_us, muscles_us, muscle_it, pipe_us, init_us, ekf_d_us;
  std::vector<Eigen::VectorXd> act, react, clinical;
  std::array<double, 4> axial_sum{};
  std::vector<double> body_res2(reference.num_bodies(), 0);
  std::vector<long> body_res_n(reference.num_bodies(), 0);
  uint32_t reserves_needed = 0, iteration_limit = 0;
  double lost = 0, res2 = 0;
  long res_n = 0;
  s.set_frames(frames.size());
  s.set_first_tracked_time(-1);
  for (const InputFrame& f : frames) {
    const auto t0 = std::chrono::steady_clock::now();
    const pipeline::TrackResult& r = tracker.Step(f.time, f.points, labeled, f.plates);
    pipe_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    s.set_initializations(s.initializations() + r.initialized);
    s.set_unassigned_points(s.unassigned_points() + r.unassigned_points);
    s.set_dropped_points(s.dropped_points() + r.dropped_points);
    if (r.initialized) init_us.push_back(r.times.init_us);
    if (!r.tracked) continue;
    if (s.first_tracked_time() < 0) s.set_first_tracked_time(f.time);
    s.set_tracked_frames(s.tracked_frames() + 1);
    lost += r.lost;
    s.set_frames_with_lost_markers(s.frames_with_lost_markers() + (r.lost > 0));
    if (!r.initialized) {
      label_us.push_back(r.times.label_us);
      ekf_us.push_back(r.times.ekf_us);
    }
    id_us.push_back(r.times.id_us);
    if (r.dynamic) ekf_d_us.push_back(r.times.ekf_d_us);
    if (reference.num_muscles() > 0) {
      muscles_us.push_back(r.times.muscles_us);
      muscle_it.push_back(r.muscle_iterations);
      reserves_needed += r.muscle_status == biomech::StaticOptimizationStatus::kReservesNeeded;
      iteration_limit += r.muscle_status == biomech::StaticOptimizationStatus::kIterationLimit ||
                         r.muscle_status == biomech::StaticOptimizationStatus::kBadInput;
    }
    const biomech::MuscleAnalysis& mus = tracker.muscles();
    act.push_back(mus.activations());
    Eigen::VectorXd jr(6 * mus.reactions().size());
    for (size_t j = 0; j < mus.reactions().size(); ++j)
      jr.segment<6>(6 * j) << mus.reactions()[j].force_B, mus.reactions()[j].moment_B;
    react.push_back(jr);
    if (tracker.clinical_model()) {
      clinical.push_back(tracker.clinical());
      for (int i = 0; i < 4; ++i) axial_sum[i] += r.axial[i];
      if (r.implausible) {
        s.set_implausible_frames(s.implausible_frames() + 1);
        (*s.mutable_implausible_reasons())[r.implausible]++;
      }
    }
    out.time.push_back(f.time);
    z.push_back(tracker.z()), zd.push_back(tracker.zd()), zdd.push_back(tracker.zdd());
    T.push_back(tracker.efforts());
    Eigen::VectorXd w(12);
    const auto& model = tracker.model();
    for (int s2 = 0; s2 < 2 && s2 < static_cast<int>(model.feet.size()); ++s2)
      w.segment<6>(6 * s2) << tracker.foot_wrenches()[model.feet[s2]].f_W,
          tracker.foot_wrenches()[model.feet[s2]].n_WG;
    feet.push_back(w);
    // Residuals of the labeled points against the estimated markers.
    biomech::KinematicsWorkspace kin(model);
    biomech::CalcBodyPoses(model, tracker.z(), &kin);
    biomech::CalcMarkerPositions(model, &kin);
    const auto& mop = tracker.marker_of_point();
    for (int c = 0; c < f.points.cols() && c < pipeline::kMaxInputColumns; ++c)
      if (mop[c] >= 0 && f.points.col(c).allFinite()) {
        const double e2 = (f.points.col(c) - kin.m.segment<3>(3 * mop[c])).squaredNorm();
        res2 += e2;
        ++res_n;
        body_res2[model.markers[mop[c]].body] += e2;
        ++body_res_n[model.markers[mop[c]].body];
      }
  }
  auto stack = [](const std::vector<Eigen::VectorXd>& v, int cols) {
    Eigen::MatrixXd m(v.size(), cols);
    for (size_t i = 0; i < v.size(); ++i) m.row(i) = v[i];
    return m;
  };
  out.z = stack(z, nz), out.zd = stack(zd, nz), out.zdd = stack(zdd, nz), out.T = stack(T, nz);
  out.feet = stack(feet, 12);
  out.activations = stack(act, reference.num_muscles());
  out.reactions = stack(react, 6 * static_cast<int>(biomech::ReactionBodies(reference).size()));
  if (!clinical.empty()) out.clinical = stack(clinical, biomech::kClinicalCount);
  for (int b = 0; b < reference.num_bodies(); ++b)
    if (body_res_n[b]) (*s.mutable_segment_residual_rms())[reference.bodies[b].name] = std::sqrt(body_res2[b] / body_res_n[b]);
  // Plausibility: the take's verdict, never silence.
  std::string verdict;
  if (s.tracked_frames() == 0) verdict = "no frame tracked";
  if (!clinical.empty()) {
    const char* seg[4] = {"right thigh", "right shank", "left thigh", "left shank"};
    for (int i = 0; i < 4; ++i) {
      const double mean = axial_sum[i] / clinical.size();
      s.add_mean_axial_rotation_deg(mean);
      if (std::abs(mean) > 30)  // a normal gait stays within about ±15° of the static's
        verdict += std::string(verdict.empty() ? "" : "; ") + seg[i] + " axially rotated " +
                   std::to_string(static_cast<int>(std::lround(mean))) + " deg from the pelvis on average";
    }
    if (s.implausible_frames() > 0.05 * s.tracked_frames())
      verdict += std::string(verdict.empty() ? "" : "; ") + std::to_string(s.implausible_frames()) +
                 " frames with joint angles beyond physiological ranges";
  }
  s.set_plausibility(verdict.empty() ? "plausible" : verdict);
  out.failure = tracker.last_failure();
  if (out.failure.empty()) out.failure = frames.empty() ? "the take has no frames" : "no frame had 4 or more points";
  s.set_muscle_frames_reserves_needed(reserves_needed);
  s.set_muscle_frames_failed(iteration_limit);
  s.set_reboots(tracker.reboots());
  s.set_lost_markers_mean(s.tracked_frames() ? lost / s.tracked_frames() : 0);
  s.set_marker_residual_rms(res_n ? std::sqrt(res2 / res_n) : 0);
  s.set_protocol(reference.protocol);
  s.set_filter(options.ekf.order == 2 ? "reference" : pipeline::ToString(options.filter));
  s.set_ekf_d_starts(tracker.ekf_d_starts());
  for (int i = 0; i < tracker.model().k.size(); ++i) s.add_scale_factors(tracker.model().k[i]);
  s.set_scaling_rms(tracker.last_scaling().rms);
  auto& t = *s.mutable_timings();
  t["label"] = Timing(label_us);
  t["ekf_k"] = Timing(ekf_us);
  t["id"] = Timing(id_us);
  t["muscles"] = Timing(muscles_us);
  t["muscle_iterations"] = Timing(muscle_it);
  t["pipeline"] = Timing(pipe_us);
  t["init"] = Timing(init_us);
  if (options.filter == pipeline::TrackerFilter::kEkfD) t["ekf_d"] = Timing(ekf_d_us);
  return out;
}

}  // namespace myolive::app
