#include "server/pipeline/offline.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

namespace myolive::pipeline {

v1::StageTiming Timing(std::vector<double> v) {
  v1::StageTiming t;
  t.set_samples(v.size());
  if (v.empty()) return t;
  std::sort(v.begin(), v.end());
  t.set_median_us(v[v.size() / 2]);
  t.set_p99_us(v[std::min(v.size() - 1, static_cast<size_t>(0.99 * v.size()))]);
  return t;
}

void StoreMuscles(const biomech::MuscleAnalysis& muscles, int i, OfflineOutput* out) {
  out->activations.row(i) = muscles.activations();
  for (size_t j = 0; j < muscles.reactions().size(); ++j)
    out->reactions.row(i).segment<6>(6 * j) << muscles.reactions()[j].force_B.transpose(),
        muscles.reactions()[j].moment_B.transpose();
}

OfflineOutput RunOffline(const biomech::Model& reference, const TrackerOptions& options,
                         const std::vector<SourceFrame>& frames, bool labeled, const biomech::Model* calibrated,
                         const std::function<void(const v1::Frame&)>& on_frame) {
  FrameLoop loop(reference, options, calibrated);
  const Tracker& tracker = loop.tracker();
  v1::Frame frame;
  OfflineOutput out;
  v1::ProcessSummary& s = out.summary;
  const int nz = reference.num_dofs;
  std::vector<Eigen::VectorXd> z, zd, zdd, T, feet, estimated;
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
  // One reported frame (the EKF-D's smoother reports each a few frames late; Flush the last).
  auto take = [&](const FrameResult& r) {
    if (!r.reported) return;
    if (on_frame) on_frame(frame);
    out.events.insert(out.events.end(), r.events.begin(), r.events.begin() + r.num_events);
    for (int k = 0; k < r.num_strides; ++k)
      if (r.strides[k].complete) {
        if (!r.strides[k].implausible) {
          out.cycles.push_back(loop.cycles().last_cycle(r.strides[k].side));
          out.cycle_stride.push_back(static_cast<int>(out.strides.size()));
        }
        out.strides.push_back(frame.gait_strides(k));  // the frame carries r.strides in order
      }
    s.set_initializations(s.initializations() + r.initialized);
    s.set_unassigned_points(s.unassigned_points() + r.unassigned_points);
    s.set_dropped_points(s.dropped_points() + r.dropped_points);
    if (r.initialized) init_us.push_back(r.times.init_us);
    if (!r.tracked) return;
    if (s.first_tracked_time() < 0) s.set_first_tracked_time(r.time);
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
    const biomech::MuscleAnalysis& mus = loop.muscles();
    act.push_back(mus.activations());
    Eigen::VectorXd jr(6 * mus.reactions().size());
    for (size_t j = 0; j < mus.reactions().size(); ++j)
      jr.segment<6>(6 * j) << mus.reactions()[j].force_B, mus.reactions()[j].moment_B;
    react.push_back(jr);
    if (loop.clinical_model()) {
      clinical.push_back(loop.clinical());
      for (int k = 0; k < 4; ++k) axial_sum[k] += r.axial[k];
      if (r.implausible) {
        s.set_implausible_frames(s.implausible_frames() + 1);
        (*s.mutable_implausible_reasons())[r.implausible]++;
      }
    }
    out.time.push_back(r.time);
    z.push_back(tracker.z()), zd.push_back(tracker.zd()), zdd.push_back(tracker.zdd());
    T.push_back(tracker.efforts());
    Eigen::VectorXd w(12);
    const auto& model = tracker.model();
    for (int s2 = 0; s2 < 2 && s2 < static_cast<int>(model.feet.size()); ++s2)
      w.segment<6>(6 * s2) << tracker.foot_wrenches()[model.feet[s2]].f_W,
          tracker.foot_wrenches()[model.feet[s2]].n_WG;
    feet.push_back(w);
    estimated.push_back(Eigen::Vector2d(tracker.foot_estimated(0), tracker.foot_estimated(1)));
    for (int b = 0; b < reference.num_bodies(); ++b) {
      res2 += loop.body_residual_ss()[b], res_n += loop.body_residual_count()[b];
      body_res2[b] += loop.body_residual_ss()[b], body_res_n[b] += loop.body_residual_count()[b];
    }
  };
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const FrameResult& r = loop.Step(i, frames[i], labeled, &frame);
    pipe_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    take(r);
  }
  for (;;) {
    const FrameResult& r = loop.Flush(&frame);
    if (!r.reported) break;
    take(r);
  }
  loop.FlushGaitEvents(&out.events);  // the take ends: what waited for confirmation stands
  auto stack = [](const std::vector<Eigen::VectorXd>& v, int cols) {
    Eigen::MatrixXd m(v.size(), cols);
    for (size_t i = 0; i < v.size(); ++i) m.row(i) = v[i];
    return m;
  };
  out.z = stack(z, nz), out.zd = stack(zd, nz), out.zdd = stack(zdd, nz), out.T = stack(T, nz);
  out.feet = stack(feet, 12);
  out.feet_estimated = stack(estimated, 2);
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
  s.set_filter(options.ekf.order == 2 ? "reference" : ToString(options.filter));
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
  if (options.filter == TrackerFilter::kEkfD) t["ekf_d"] = Timing(ekf_d_us);
  return out;
}

}  // namespace myolive::pipeline
