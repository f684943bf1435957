// Runs the tracker over a virtual-lab take and measures it against the truth.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "drivers/virtual_lab/virtual_lab.h"
#include "server/pipeline/tracker.h"

namespace myolive::testing {

struct TrackingScore {
  int frames = 0, tracked = 0, reboots = 0, swaps = 0, ghosts_taken = 0, initializations = 0;
  double mean_angle_rms_deg = 0, worst_angle_rms_deg = 0, leg_flexion_rms_deg = 0;
  std::string worst_dof;
  std::vector<double> label_us, ekf_us;
};

// `settle`: seconds after each (re)initialization excluded from the error statistics.
inline TrackingScore Evaluate(const vlab::Take& take, bool unlabeled,
                              const pipeline::TrackerOptions& opt = {}, double settle = 0.5) {
  const biomech::Model reference = [&] {
    biomech::Model m = take.model;  // the subject's topology with reference geometry
    biomech::ApplyScaleFactors(Eigen::VectorXd::Ones(m.num_scale_factors), &m);
    return m;
  }();
  pipeline::Tracker tracker(reference, opt);
  TrackingScore s;
  const int nz = reference.num_dofs, nm = reference.num_markers();
  std::vector<double> se(nz, 0);
  int counted = 0;
  double last_init = -1e9;
  const int cols = take.markers.num_markers();
  Eigen::Matrix3Xd pts(3, cols);
  for (int f = 0; f < take.num_frames(); ++f) {
    for (int c = 0; c < cols; ++c) pts.col(c) = take.markers.xyz.row(f).segment<3>(3 * c).transpose();
    const auto& r = tracker.Step(take.time[f], pts, !unlabeled, vlab::PlateSamples(take.plates, f));
    ++s.frames;
    s.initializations += r.initialized;
    if (r.initialized) last_init = take.time[f];
    if (!r.tracked) continue;
    ++s.tracked;
    if (r.times.label_us > 0 || r.times.ekf_us > 0) {
      s.label_us.push_back(r.times.label_us);
      s.ekf_us.push_back(r.times.ekf_us);
    }
    if (unlabeled) {
      const auto& mop = tracker.marker_of_point();
      for (int c = 0; c < cols; ++c) {
        const int m = mop[c];
        if (m < 0) continue;
        const std::string& truth = take.labels[f][c];
        if (truth == "ghost") ++s.ghosts_taken;
        else if (truth != reference.markers[m].name) ++s.swaps;
      }
    }
    if (take.time[f] - last_init < settle) continue;
    ++counted;
    const auto z = tracker.filter().z();
    for (int j = 0; j < nz; ++j) se[j] += std::pow(z[j] - take.z(f, j), 2);
  }
  s.reboots = tracker.reboots();
  int n_rot = 0;
  for (int j = 0; j < nz; ++j) {
    const biomech::Body& b = reference.bodies[reference.dof_body[j]];
    if (b.joint == biomech::JointType::kFree && j - b.first_dof < 3) continue;
    const double rms = counted ? std::sqrt(se[j] / counted) * 180 / M_PI : 0;
    s.mean_angle_rms_deg += rms;
    ++n_rot;
    if (rms > s.worst_angle_rms_deg) s.worst_angle_rms_deg = rms, s.worst_dof = reference.dof_names[j];
  }
  s.mean_angle_rms_deg /= std::max(1, n_rot);
  int n_leg = 0;
  for (const char* name : {"thigh_r_beta", "thigh_l_beta", "shank_r_beta", "shank_l_beta",
                           "foot_r_beta", "foot_l_beta"}) {
    const int j = reference.FindDof(name).value;
    if (j < 0 || counted == 0) continue;
    s.leg_flexion_rms_deg += std::sqrt(se[j] / counted) * 180 / M_PI;
    ++n_leg;
  }
  s.leg_flexion_rms_deg /= std::max(1, n_leg);
  (void)nm;
  return s;
}

}  // namespace myolive::testing
