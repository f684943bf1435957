#include "drivers/virtual_lab/virtual_lab.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "drivers/virtual_lab/motions.h"
#include "server/biomech/body_parameters.h"
#include "server/biomech/butterworth.h"
#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/kinematics.h"

namespace myolive::vlab {

using biomech::BodyWrench;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

void Check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

}  // namespace

Eigen::MatrixXd SkinArtefact(int n, int cols, double rate, double cutoff, double sigma,
                             std::mt19937_64& rng, bool zero_phase) {
  std::normal_distribution<double> normal(0, 1);
  const int pad = static_cast<int>(3 * rate / cutoff);  // lets the filter settle
  Eigen::MatrixXd skin(n + 2 * pad, cols);
  for (int i = 0; i < skin.size(); ++i) skin.data()[i] = normal(rng);
  const biomech::Biquad f = biomech::ButterworthLowPass(cutoff, rate);
  if (zero_phase) {
    biomech::FilterForwardBackward(f, skin);
  } else {
    biomech::FilterForward(f, skin);
  }
  Eigen::MatrixXd core = skin.middleRows(pad, n);
  for (int c = 0; c < cols; ++c) {
    const double mean = core.col(c).mean();
    const double sd = std::sqrt((core.col(c).array() - mean).square().mean());
    core.col(c) = (core.col(c).array() - mean) * (sigma / sd);
  }
  return core;
}

std::vector<biomech::PlateSample> PlateSamples(const Eigen::MatrixXd& plates, int frame) {
  std::vector<biomech::PlateSample> s(plates.cols() / 6);
  for (size_t j = 0; j < s.size(); ++j) {
    s[j].f_W = plates.row(frame).segment<3>(6 * j).transpose();
    s[j].n_WO = plates.row(frame).segment<3>(6 * j + 3).transpose();
  }
  return s;
}

void CalcFrameTruth(const biomech::Model& model, const Motion& motion, double t,
                    biomech::KinematicsWorkspace* kin, biomech::DynamicsWorkspace* dyn,
                    FrameTruth* out) {
  PoseDerivatives(motion, t, &out->z, &out->zd, &out->zdd);
  const VectorXd &zd = out->zd, &zdd = out->zdd;
  biomech::CalcBodyPoses(model, out->z, kin);
  biomech::CalcBodyVelocities(model, zd, kin);
  // The ground's wrench that the motion needs: the root's residual with no external load.
  for (auto& w : dyn->external) w = BodyWrench();
  biomech::SolveInverseDynamics(model, *kin, zd, zdd, dyn);
  const Vector3d F = dyn->T.head<3>(), M_P = dyn->T.segment<3>(3);  // about the pelvis origin
  const Vector3d O = kin->p_WB[0];
  const Contact c = motion.ContactAt(t);
  out->feet = {};
  if (c.on_ground[0] || c.on_ground[1]) {
    // Whole-body centre of pressure on the floor z = 0 and free moment about z.
    const biomech::CenterOfPressure whole =
        biomech::CalcCenterOfPressure(F, M_P, O, Eigen::Matrix3d::Identity(), -O.z());
    const Vector3d& cop = whole.point;
    const double tau = whole.free_moment;
    // Each foot's share: force by weight, centre of pressure at its contact point shifted by
    // the common δ that reproduces the whole-body moment, free moment by weight. The contact
    // point: mid-foot when flat, moving to the heel as the toes tilt up and to the ball (the
    // toes' joint) as the heel rises, over 0.15 rad of tilt.
    Vector3d nominal[2], mean = Vector3d::Zero();
    for (int s = 0; s < 2; ++s) {
      const int b = model.feet[s];
      const FootContact fc = FootContactPoints(model, b);
      const Vector3d mid(0.05 * biomech::BodyScale(model.bodies[b], model.k).x(), 0, fc.heel.z());
      const double tilt = kin->R_WB[b](2, 0);  // > 0: toes up
      const Vector3d point = mid + ((tilt > 0 ? fc.heel : fc.ball) - mid) * SmoothStep(std::abs(tilt) / 0.15);
      nominal[s] = kin->p_WB[b] + kin->R_WB[b] * Vector3d(point.x(), 0, fc.heel.z());
      nominal[s].z() = 0;
      mean += c.weight[s] * nominal[s];
    }
    for (int s = 0; s < 2; ++s) {
      if (c.weight[s] <= 0) continue;
      FootTruth& foot = out->feet[s];
      foot.force = c.weight[s] * F;
      foot.cop = nominal[s] + (cop - mean);
      foot.free_moment = c.weight[s] * tau;
      for (int j = 0; j < static_cast<int>(model.force_plates.size()); ++j)
        if (biomech::OverPlate(model.force_plates[j], nominal[s])) foot.plate = j;
    }
  }
  for (int s = 0; s < 2; ++s) {
    const FootTruth& foot = out->feet[s];
    const int b = model.feet[s];
    const Vector3d G = biomech::CenterOfGravity(model, *kin, b);
    dyn->external[b].f_W = foot.force;
    dyn->external[b].n_WG = (foot.cop - G).cross(foot.force) + Vector3d(0, 0, foot.free_moment);
  }
  biomech::SolveInverseDynamics(model, *kin, zd, zdd, dyn);
  out->T = dyn->T;
}

Take GenerateTake(const biomech::Model& reference, const SynthOptions& o) {
  Check(o.duration > 0 && o.duration <= 3600, "duration must be in (0, 3600] s");
  Check(o.rate >= 10 && o.rate <= 2000, "rate must be in [10, 2000] Hz");
  Check(o.mass >= 20 && o.mass <= 250, "mass must be in [20, 250] kg");
  Check(o.height == 0 || (o.height >= 1.0 && o.height <= 2.3), "height must be in [1.0, 2.3] m");
  Check(o.occlusion >= 0 && o.occlusion < 1, "occlusion must be in [0, 1)");
  Check(o.occlusion_burst >= 0 && o.occlusion_burst < o.duration, "occlusion burst too long");
  Check(o.ghosts >= 0 && o.ghosts <= 1000, "ghosts must be in [0, 1000]");
  Check(reference.feet.size() == 2, "the virtual lab needs a model with two feet");
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> uniform(0, 1);

  Take take;
  take.model = reference;
  biomech::Model& model = take.model;
  take.height = o.height > 0 ? o.height : 1.55 + 0.35 * uniform(rng);
  take.mass = o.mass;
  VectorXd k(model.num_scale_factors);
  for (int i = 0; i < k.size(); ++i)
    k[i] = take.height / kReferenceHeight * (1 + 0.03 * std::clamp(normal(rng), -2.5, 2.5));
  biomech::ApplyScaleFactors(k, &model);
  biomech::ScaleBodySegmentParameters(o.mass, &model);
  Check(o.wand_offset >= 0 && o.wand_offset <= 0.2, "wand offset must be in [0, 0.2] m");
  if (o.wand_offset > 0) {  // its own stream: the rest of the take is as without it
    std::mt19937_64 wand_rng(o.seed ^ 0x9e3779b97f4a7c15ull);
    for (biomech::Marker& mk : model.markers) {
      if (!mk.placement_free) continue;
      Vector3d d(normal(wand_rng), normal(wand_rng), normal(wand_rng));
      mk.p_BM += d.normalized() * o.wand_offset * uniform(wand_rng);
    }
  }

  const auto motion = MakeMotion(ParseMotion(o.motion), model);
  const int n = static_cast<int>(std::floor(o.duration * o.rate)) + 1;
  const int nz = model.num_dofs, nm = model.num_markers(), np = model.force_plates.size();
  take.time.resize(n);
  take.z.resize(n, nz), take.zd.resize(n, nz), take.zdd.resize(n, nz), take.T.resize(n, nz);
  take.feet.resize(n);
  take.plates_true = Eigen::MatrixXd::Zero(n, 6 * np);
  take.ground_velocity.resize(n, 3);
  Eigen::MatrixXd m_true(n, 3 * nm);

  biomech::KinematicsWorkspace kin(model);
  biomech::DynamicsWorkspace dyn(model);
  FrameTruth ft;
  for (int f = 0; f < n; ++f) {
    const double t = f / o.rate;
    take.time[f] = t;
    CalcFrameTruth(model, *motion, t, &kin, &dyn, &ft);
    take.z.row(f) = ft.z, take.zd.row(f) = ft.zd, take.zdd.row(f) = ft.zdd, take.T.row(f) = ft.T;
    take.feet[f] = ft.feet;
    take.ground_velocity.row(f) = motion->GroundVelocity(t).transpose();
    biomech::CalcMarkerPositions(model, &kin);
    m_true.row(f) = kin.m;
    for (int s = 0; s < 2; ++s) {
      const FootTruth& foot = ft.feet[s];
      if (foot.plate < 0) continue;
      const Vector3d Oj = model.force_plates[foot.plate].origin;
      take.plates_true.row(f).segment<3>(6 * foot.plate) += foot.force.transpose();
      take.plates_true.row(f).segment<3>(6 * foot.plate + 3) +=
          ((foot.cop - Oj).cross(foot.force) + Vector3d(0, 0, foot.free_moment)).transpose();
    }
  }

  // The contacts' changes between frames, each bisected to 1 µs.
  for (int f = 1; f < n; ++f) {
    const Contact c0 = motion->ContactAt(take.time[f - 1]), c1 = motion->ContactAt(take.time[f]);
    for (int s = 0; s < 2; ++s) {
      if (c0.on_ground[s] == c1.on_ground[s]) continue;
      double a = take.time[f - 1], b = take.time[f];
      while (b - a > 1e-6) {
        const double mid = 0.5 * (a + b);
        (motion->ContactAt(mid).on_ground[s] == c0.on_ground[s] ? a : b) = mid;
      }
      take.events.push_back({s, c1.on_ground[s], 0.5 * (a + b)});
    }
  }
  std::sort(take.events.begin(), take.events.end(), [](const ContactEvent& x, const ContactEvent& y) { return x.time < y.time; });

  // Sensors. Plates: white noise on every component.
  take.plates = take.plates_true;
  if (o.noise)
    for (int i = 0; i < take.plates.size(); ++i) take.plates.data()[i] += o.plate_noise * normal(rng);
  // Markers: skin artefact (Gaussian, low-pass at skin_cutoff, scaled to σ) + camera noise.
  Eigen::MatrixXd m = m_true;
  if (o.noise && nm > 0) {
    m += SkinArtefact(n, 3 * nm, o.rate, o.skin_cutoff, o.skin_noise, rng);
    for (int i = 0; i < m.size(); ++i) m.data()[i] += o.camera_noise * normal(rng);
  }
  // Occlusions.
  const double burst_at = o.occlusion_burst_at >= 0 ? o.occlusion_burst_at : 0.5 * o.duration;
  for (int f = 0; f < n; ++f) {
    const bool burst = o.occlusion_burst > 0 && take.time[f] >= burst_at &&
                       take.time[f] < burst_at + o.occlusion_burst;
    for (int i = 0; i < nm; ++i)
      if (burst || (o.occlusion > 0 && uniform(rng) < o.occlusion))
        m.row(f).segment<3>(3 * i).setConstant(NAN);
  }
  // Ghosts and labels.
  files::MarkerTable& out = take.markers;
  out.rate = o.rate;
  out.time = take.time;
  const int cols = nm + o.ghosts;
  out.xyz = Eigen::MatrixXd::Constant(n, 3 * cols, NAN);
  if (o.unlabeled) {
    for (int i = 0; i < cols; ++i) out.names.push_back("P" + std::to_string(i + 1));
    take.labels.assign(n, std::vector<std::string>(cols));
  } else {
    for (const auto& mk : model.markers) out.names.push_back(mk.name);
    for (int g = 0; g < o.ghosts; ++g) out.names.push_back("ghost" + std::to_string(g + 1));
  }
  std::vector<int> order(cols);
  for (int f = 0; f < n; ++f) {
    const Vector3d center = take.z.row(f).head<3>().transpose();
    std::vector<std::pair<Vector3d, std::string>> points;
    for (int i = 0; i < nm; ++i) points.emplace_back(m.row(f).segment<3>(3 * i), model.markers[i].name);
    for (int g = 0; g < o.ghosts; ++g)
      points.emplace_back(Vector3d(center.x() + 2 * uniform(rng) - 1,
                                   center.y() + 2 * uniform(rng) - 1, 2 * uniform(rng)),
                          "ghost");
    if (!o.unlabeled) {
      for (int i = 0; i < cols; ++i) out.xyz.row(f).segment<3>(3 * i) = points[i].first;
      continue;
    }
    points.erase(std::remove_if(points.begin(), points.end(),
                                [](const auto& p) { return !p.first.allFinite(); }),
                 points.end());
    std::shuffle(points.begin(), points.end(), rng);
    for (size_t i = 0; i < points.size(); ++i) {
      out.xyz.row(f).segment<3>(3 * i) = points[i].first;
      take.labels[f][i] = points[i].second;
    }
  }
  return take;
}

}  // namespace myolive::vlab
