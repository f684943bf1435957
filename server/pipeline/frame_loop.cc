#include "server/pipeline/frame_loop.h"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "server/biomech/body_parameters.h"

namespace myolive::pipeline {

void FillGeometry(const biomech::Model& m, const Eigen::Ref<const Eigen::VectorXd>& z,
                  biomech::KinematicsWorkspace* kin, biomech::MuscleWorkspace* mus, v1::Frame* f) {
  biomech::CalcBodyPoses(m, z, kin);
  biomech::CalcMarkerPositions(m, kin);
  f->clear_body_positions(), f->clear_body_rotations(), f->clear_markers();
  f->clear_muscle_points(), f->clear_muscle_point_counts();
  for (int b = 0; b < m.num_bodies(); ++b) {
    const Eigen::Quaterniond q(kin->R_WB[b]);
    for (int i = 0; i < 3; ++i) f->add_body_positions(static_cast<float>(kin->p_WB[b][i]));
    f->add_body_rotations(q.w()), f->add_body_rotations(q.x()), f->add_body_rotations(q.y()),
        f->add_body_rotations(q.z());
  }
  for (int i = 0; i < kin->m.size(); ++i) f->add_markers(static_cast<float>(kin->m[i]));
  if (m.num_muscles() == 0) return;
  biomech::CalcMusclePaths(m, *kin, mus);
  for (const biomech::Muscle& mu : m.muscles) {
    uint32_t count = 0;
    for (int k = mu.first_point; k < mu.first_point + mu.num_points; ++k) {
      if (!mus->active[k]) continue;
      ++count;
      for (int i = 0; i < 3; ++i) f->add_muscle_points(static_cast<float>(mus->p_W(i, k)));
    }
    f->add_muscle_point_counts(count);
  }
}

void EncodeRawFrame(uint64_t number, const SourceFrame& in, v1::RawFrame* raw) {
  raw->Clear();
  raw->set_number(number);
  raw->set_time(in.time);
  for (int c = 0; c < in.points.cols(); ++c)
    for (int i = 0; i < 3; ++i) raw->add_points(static_cast<float>(in.points(i, c)));
  for (const biomech::PlateSample& p : in.plates) {
    for (int i = 0; i < 3; ++i) raw->add_plates(static_cast<float>(p.f_W[i]));
    for (int i = 0; i < 3; ++i) raw->add_plates(static_cast<float>(p.n_WO[i]));
  }
  if (!in.ground_velocity.isZero())
    for (int i = 0; i < 3; ++i) raw->add_ground_velocity(static_cast<float>(in.ground_velocity[i]));
}

void DecodeRawFrame(const v1::RawFrame& raw, SourceFrame* in) {
  in->time = raw.time();
  in->points.resize(3, raw.points_size() / 3);
  for (int c = 0; c < in->points.cols(); ++c)
    for (int i = 0; i < 3; ++i) in->points(i, c) = raw.points(3 * c + i);
  in->plates.assign(raw.plates_size() / 6, {});
  for (size_t p = 0; p < in->plates.size(); ++p)
    for (int i = 0; i < 3; ++i)
      in->plates[p].f_W[i] = raw.plates(6 * p + i), in->plates[p].n_WO[i] = raw.plates(6 * p + 3 + i);
  in->ground_velocity.setZero();
  if (raw.ground_velocity_size() == 3)
    for (int i = 0; i < 3; ++i) in->ground_velocity[i] = raw.ground_velocity(i);
}

FrameLoop::FrameLoop(const biomech::Model& reference, const TrackerOptions& options,
                     const biomech::Model* calibrated)
    : reference_(reference), options_(options),
      tracker_(std::make_unique<Tracker>(reference, options, calibrated)), muscles_(reference, options.muscles),
      kin_(reference), mus_(reference), body_ss_(reference.num_bodies()), body_n_(reference.num_bodies()) {
  MakeClinicalModel();
  ResetHeld();
  // The heel and toe markers where the protocol has them on the feet (points of the feet's speed).
  auto is = [](const std::string& name, const char* a, const char* b) {
    return name.find(a) != std::string::npos || name.find(b) != std::string::npos;
  };
  for (size_t s = 0; s < reference.feet.size() && s < 2; ++s)
    for (int i = 0; i < reference.num_markers(); ++i) {
      const biomech::Marker& mk = reference.markers[i];
      if (mk.body != reference.feet[s]) continue;
      if (is(mk.name, "HEE", "Heel")) heel_marker_[s] = i;
      if (is(mk.name, "TOE", "Toe")) toe_marker_[s] = i;
    }
}

void FrameLoop::Reset(const TrackerOptions& options, const biomech::Model* calibrated) {
  options_ = options;
  tracker_ = std::make_unique<Tracker>(reference_, options, calibrated);
  MakeClinicalModel();
  ResetHeld();
  gait_.Reset();
  cycles_.Reset();
}

void FrameLoop::ResetHeld() {
  held_.assign(tracker_->lag() ? tracker_->lag() + 1 : 0, HeldInput());
  for (HeldInput& h : held_) h.points.resize(3, kMaxInputColumns);
}

// The anatomical frames from the calibrated model (none before the subject is scaled).
void FrameLoop::MakeClinicalModel() {
  clinical_model_.reset();
  if (!tracker_->scaled()) return;
  try {
    clinical_model_ = biomech::MakeClinicalModel(tracker_->model());
    clinical_model_->moment_frame = options_.moment_frame;
  } catch (const std::invalid_argument&) {
    // a model without the clinical segments: no clinical variables
  }
}

const FrameResult& FrameLoop::Step(uint64_t number, const SourceFrame& in, bool labeled, v1::Frame* out) {
  // The ground's displacement since the take began (a treadmill's belts; trapezoidal).
  const double dt = in.time - last_time_;
  if (dt > 0 && dt < 1) ground_travel_ += 0.5 * (ground_velocity_ + in.ground_velocity) * dt;
  last_time_ = in.time, ground_velocity_ = in.ground_velocity;
  if (!held_.empty()) {  // this input, held as long as the tracker holds its frame
    HeldInput& h = held_[static_cast<size_t>(tracker_->steps() % static_cast<long>(held_.size()))];
    h.number = number, h.time = in.time, h.arrival = in.arrival;
    if (h.points.cols() < in.points.cols()) h.points.resize(3, in.points.cols());  // beyond the usual capacity
    h.columns = static_cast<int>(in.points.cols());
    h.points.leftCols(h.columns) = in.points;
    h.ground_velocity = ground_velocity_, h.ground_travel = ground_travel_;
  }
  const bool was_scaled = tracker_->scaled();
  static_cast<TrackResult&>(result_) = tracker_->Step(in.time, in.points, labeled, in.plates);
  if (!was_scaled && tracker_->scaled()) MakeClinicalModel();  // the subject just scaled
  if (held_.empty())
    return Finish(number, in.time, in.arrival, in.points, ground_velocity_, ground_travel_, out);
  return FinishHeld(out);
}

const FrameResult& FrameLoop::Flush(v1::Frame* out) {
  if (held_.empty()) {
    static_cast<TrackResult&>(result_) = TrackResult();
    result_.reported = false;
  } else {
    static_cast<TrackResult&>(result_) = tracker_->Flush();
  }
  return FinishHeld(out);
}

const FrameResult& FrameLoop::FinishHeld(v1::Frame* out) {
  if (!result_.reported) {
    out->Clear();
    result_.num_events = result_.num_strides = 0;
    return result_;
  }
  const HeldInput& h = held_[static_cast<size_t>(tracker_->reported_step() % static_cast<long>(held_.size()))];
  return Finish(h.number, h.time, h.arrival, h.points.leftCols(h.columns), h.ground_velocity, h.ground_travel, out);
}

const FrameResult& FrameLoop::Finish(uint64_t number, double time, std::chrono::steady_clock::time_point arrival,
                                     const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                     const Eigen::Vector3d& ground_velocity, const Eigen::Vector3d& ground_travel,
                                     v1::Frame* out) {
  result_.number = number, result_.time = time, result_.arrival = arrival;
  result_.muscle_status = biomech::StaticOptimizationStatus::kConverged;
  result_.muscle_iterations = 0;
  result_.implausible = nullptr, result_.implausible_value = 0, result_.axial = {};
  result_.num_events = result_.num_strides = 0;
  if (result_.tracked) {
    Muscles();
    Clinical();
    GaitEvents(time, ground_velocity, ground_travel);
  }
  out->Clear();
  out->set_number(number);
  Encode(time, points, out);
  return result_;
}

void FrameLoop::Muscles() {
  const biomech::Model& m = tracker_->model();
  if (m.num_muscles() == 0) return;
  const auto t0 = std::chrono::steady_clock::now();
  result_.muscle_status = muscles_.Run(m, tracker_->kinematics(), tracker_->dynamics());
  result_.muscle_iterations = muscles_.iterations();
  result_.times.muscles_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

namespace {

// Physiological ranges (generous: pathological gait included). A frame beyond them is tracked
// but implausible, and says which variable (static strings: nothing allocated per frame).
void CheckPlausibility(const Eigen::VectorXd& clinical, FrameResult* r) {
  struct Range { int index; double lo, hi; const char* what[2]; };
  static const Range kRanges[] = {
      {biomech::kHipAngles, -40, 130, {"right hip flexion", "left hip flexion"}},
      {biomech::kHipAngles + 1, -50, 50, {"right hip adduction", "left hip adduction"}},
      {biomech::kHipAngles + 2, -60, 60, {"right hip rotation", "left hip rotation"}},
      {biomech::kKneeAngles, -25, 160, {"right knee flexion", "left knee flexion"}},
      {biomech::kKneeAngles + 1, -35, 35, {"right knee adduction", "left knee adduction"}},
      {biomech::kKneeAngles + 2, -60, 60, {"right knee rotation", "left knee rotation"}},
      {biomech::kAnkleAngles, -70, 60, {"right ankle dorsiflexion", "left ankle dorsiflexion"}},
      {biomech::kAnkleAngles + 2, -60, 60, {"right ankle rotation", "left ankle rotation"}}};
  static const char* const kAxial[4] = {
      "right thigh axial rotation to the pelvis", "right shank axial rotation to the pelvis",
      "left thigh axial rotation to the pelvis", "left shank axial rotation to the pelvis"};
  r->implausible = nullptr;
  for (int s = 0; s < 2 && !r->implausible; ++s)
    for (const Range& g : kRanges) {
      const double v = clinical[s * biomech::kClinicalPerSide + g.index];
      if (std::isfinite(v) && (v < g.lo || v > g.hi)) {
        r->implausible = g.what[s];
        r->implausible_value = v;
        break;
      }
    }
  for (int i = 0; i < 4 && !r->implausible; ++i)
    if (std::abs(r->axial[i]) > 45) r->implausible = kAxial[i], r->implausible_value = r->axial[i];
}

}  // namespace

void FrameLoop::Clinical() {
  if (!clinical_model_) return;
  const biomech::Model& m = tracker_->model();
  biomech::CalcClinical(m, *clinical_model_, tracker_->kinematics(), &tracker_->dynamics(), options_.subject_mass,
                        clinical_);
  result_.axial = biomech::AxialRotationsToPelvis(*clinical_model_, tracker_->kinematics());
  CheckPlausibility(clinical_, &result_);
}

void FrameLoop::GaitEvents(double time, const Eigen::Vector3d& ground_velocity, const Eigen::Vector3d& ground_travel) {
  const biomech::Model& m = tracker_->model();
  if (m.feet.size() < 2) return;
  const biomech::KinematicsWorkspace& kin = tracker_->kinematics();
  // In the ground's frame (a treadmill's belts: positions less their travel, velocities less
  // theirs); on the floor the lab's.
  const Eigen::Vector3d& vg = ground_velocity;
  biomech::GaitFrame g;
  g.time = time;
  g.velocity = kin.v_WBo[0] - vg;
  std::array<Eigen::Vector3d, 2> sole_heel;
  std::array<std::array<Eigen::Vector3d, 2>, 2> sole_points;  // per side: heel, ball (lab)
  std::array<double, 2> sole_speed{};                         // their slowest, ground frame
  for (int s = 0; s < 2; ++s) {
    const int foot = m.feet[s];
    // A point's velocity over the ground, from the tracker's velocity state (lever from the foot).
    auto velocity = [&](const Eigen::Vector3d& lever) -> Eigen::Vector3d {
      return kin.v_WBo[foot] + kin.w_WB[foot].cross(lever) - vg;
    };
    // The sole's heel (at rest in early stance: also where the strides are measured) and ball.
    const biomech::FootContact sole = biomech::FootContactPoints(m, foot);
    const Eigen::Vector3d heel = kin.R_WB[foot] * sole.heel, ball = kin.R_WB[foot] * sole.ball;
    sole_points[s] = {kin.p_WB[foot] + heel, kin.p_WB[foot] + ball};
    sole_heel[s] = sole_points[s][0] - ground_travel;
    // The slowest point of the sole's line from heel to ball: the velocity is linear along it.
    // (A foot in stance turns about a point of its sole — its heel, flat, its ball — and so does
    // the estimate whose turning rate errs: its slowest point moves along the sole.)
    const Eigen::Vector3d v_heel = velocity(heel), along = velocity(ball) - v_heel;
    const double u = along.squaredNorm() > 0 ? std::clamp(-v_heel.dot(along) / along.squaredNorm(), 0.0, 1.0) : 0;
    sole_speed[s] = (v_heel + u * along).norm();
    // The foot's slowest point on the ground: that, or the heel or toe marker.
    g.foot_speed[s] = sole_speed[s];
    for (const int i : {heel_marker_[s], toe_marker_[s]})
      if (i >= 0) g.foot_speed[s] = std::min(g.foot_speed[s], velocity(kin.R_WB[foot] * m.markers[i].p_BM).norm());
    if (!m.force_plates.empty()) g.plate_load[s] = tracker_->dynamics().external[foot].f_W.z();
  }
  // A loaded plate under both feet (a treadmill's cross-step): its load is not attributable. The
  // plate events give way to the kinematic ones, and the joint moments and powers of both legs
  // are left out of this frame.
  const bool shared = SharedPlate(sole_points, sole_speed);
  if (shared) {
    g.plate_load = {NAN, NAN};
    for (int s = 0; s < 2; ++s)
      clinical_.segment(s * biomech::kClinicalPerSide + biomech::kHipMoment,
                        biomech::kClinicalPerSide - biomech::kHipMoment).setConstant(NAN);
  }
  result_.num_events = gait_.Step(g);
  result_.events = gait_.events();
  biomech::CycleFrame c;
  c.time = time;
  c.clinical = clinical_model_ ? &clinical_ : nullptr;
  c.heel = sole_heel;
  // The whole body's centre of mass for the strides' speed and direction: it averages the
  // markers' artefacts over every segment (the pelvis alone carries its four markers').
  c.velocity = biomech::CenterOfMassVelocity(m, kin) - vg;
  c.vertical_load = g.plate_load;
  c.load_shared = shared;
  c.body_weight = biomech::TotalMass(m) * m.gravity.norm();
  result_.num_strides = cycles_.Step(c, result_.events.data(), result_.num_events);
  result_.strides = cycles_.strides();
}

bool FrameLoop::SharedPlate(const std::array<std::array<Eigen::Vector3d, 2>, 2>& sole,
                            const std::array<double, 2>& sole_speed) const {
  const biomech::Model& m = tracker_->model();
  const biomech::PlateAssignment& a = tracker_->plate_assignment();
  for (int p = 0; p < a.num_plates; ++p) {
    if (!(a.reading[p].normal_force > gait_.options().strike_n) || m.force_plates[p].foot >= 0) continue;
    const double surface = biomech::CalcPlateFrame(m.force_plates[p]).center_W.z();
    int on = 0;
    for (int s = 0; s < 2; ++s) {
      bool over = false;
      for (const Eigen::Vector3d& x : sole[s])
        over |= biomech::OverPlate(m.force_plates[p], x) && x.z() - surface < kOnPlateHeight;
      on += over && sole_speed[s] < kOnPlateSpeed;
    }
    if (on == 2) return true;
  }
  return false;
}

void FrameLoop::FlushGaitEvents(std::vector<biomech::GaitEvent>* out) {
  const int n = gait_.Flush();
  out->insert(out->end(), gait_.events().begin(), gait_.events().begin() + n);
}

void FrameLoop::Encode(double time, const Eigen::Ref<const Eigen::Matrix3Xd>& points, v1::Frame* f) {
  const FrameResult& r = result_;
  const Tracker& tracker = *tracker_;
  const biomech::Model& m = tracker.model();
  f->set_time(time);
  f->set_state(r.state == TrackState::kTracking ? v1::TRACKING
               : r.rebooted                      ? v1::REBOOTING
               : points.cols() > 0               ? v1::LABELING
                                                 : v1::WAITING_FOR_MARKERS);
  for (int c = 0; c < points.cols(); ++c) {
    if (!points.col(c).allFinite()) continue;
    for (int i = 0; i < 3; ++i) f->add_points(static_cast<float>(points(i, c)));
    f->add_point_labels(c < kMaxInputColumns ? tracker.marker_of_point()[c] : -1);
  }
  v1::Quality* q = f->mutable_quality();
  if (r.tracked) {
    FillGeometry(m, tracker.z(), &kin_, &mus_, f);  // leaves the estimated markers in kin_.m
    const auto z = tracker.z();
    for (int j = 0; j < z.size(); ++j) f->add_coordinates(static_cast<float>(z[j]));
    const Eigen::VectorXd& T = tracker.efforts();
    for (int j = 0; j < T.size(); ++j) f->add_efforts(static_cast<float>(T[j]));
    for (size_t s = 0; s < m.feet.size(); ++s) {
      const biomech::BodyWrench& w = tracker.foot_wrenches()[m.feet[s]];
      v1::FootReaction* fr = f->add_feet();
      fr->set_body(m.feet[s]);
      for (int i = 0; i < 3; ++i) fr->add_force(static_cast<float>(w.f_W[i]));
      const auto& a = tracker.plate_assignment();
      int plate = -1;
      for (int p = 0; p < a.num_plates; ++p)
        if (a.foot[p] == static_cast<int>(s) && a.reading[p].loaded) plate = p;
      fr->set_plate(plate);
      fr->set_estimated(tracker.foot_estimated(static_cast<int>(s)));
      if (plate >= 0) {
        for (int i = 0; i < 3; ++i) fr->add_cop(static_cast<float>(a.reading[plate].cop_W[i]));
      } else if (fr->estimated() && w.f_W.z() > 10) {  // the estimate's centre of pressure on the floor (z = 0)
        const Eigen::Vector3d G = biomech::CenterOfGravity(m, tracker.kinematics(), m.feet[s]);
        const Eigen::Vector3d cop = biomech::CalcCenterOfPressure(w.f_W, w.n_WG, G, Eigen::Matrix3d::Identity(), -G.z()).point;
        for (int i = 0; i < 3; ++i) fr->add_cop(static_cast<float>(cop[i]));
      }
    }
    const biomech::MuscleAnalysis& mus = muscles_;
    for (int i = 0; i < mus.activations().size(); ++i)
      f->add_muscle_activations(static_cast<float>(mus.activations()[i]));
    for (const biomech::JointReactionLoad& jr : mus.reactions()) {
      v1::JointReaction* o = f->add_joint_reactions();
      for (int i = 0; i < 3; ++i)
        o->add_force(static_cast<float>(jr.force_B[i])), o->add_moment(static_cast<float>(jr.moment_B[i]));
    }
    q->set_residual_force(static_cast<float>(T.head<3>().norm()));
    q->set_residual_moment(static_cast<float>(T.segment<3>(3).norm()));
    // Residuals of the labeled points, per segment.
    std::fill(body_ss_.begin(), body_ss_.end(), 0.0);
    std::fill(body_n_.begin(), body_n_.end(), 0);
    double total = 0;
    int n = 0;
    for (int c = 0; c < points.cols() && c < kMaxInputColumns; ++c) {
      const int mk = tracker.marker_of_point()[c];
      if (mk < 0 || !points.col(c).allFinite()) continue;
      const double e2 = (points.col(c) - kin_.m.segment<3>(3 * mk)).squaredNorm();
      total += e2, ++n;
      const int b = m.markers[mk].body;
      body_ss_[b] += e2, ++body_n_[b];
    }
    int worst = -1;
    double worst_rms = 0;
    for (int b = 0; b < m.num_bodies(); ++b)
      if (body_n_[b] && std::sqrt(body_ss_[b] / body_n_[b]) > worst_rms)
        worst = b, worst_rms = std::sqrt(body_ss_[b] / body_n_[b]);
    q->set_marker_residual(n ? static_cast<float>(std::sqrt(total / n)) : 0.f);
    q->set_worst_segment(worst);
    q->set_worst_segment_residual(static_cast<float>(worst_rms));
    if (r.implausible) {
      q->set_implausible(r.implausible);  // the field keeps its capacity across frames
      q->set_implausible_value(static_cast<float>(r.implausible_value));
    }
    if (clinical_model_) {
      for (double a : r.axial) q->add_axial_rotation_deg(static_cast<float>(a));
      for (int i = 0; i < clinical_.size(); ++i) f->add_clinical(static_cast<float>(clinical_[i]));
    }
  }
  q->set_markers_seen(r.markers_used);
  q->set_markers_lost(r.lost);
  q->set_unassigned_points(r.unassigned_points);
  q->set_innovation(static_cast<float>(r.nis));
  q->set_reboots(tracker.reboots());
  q->set_ekf_d(r.dynamic);
  v1::StageTimes* t = f->mutable_timings();
  t->set_label_us(r.times.label_us), t->set_ekf_us(r.times.ekf_us), t->set_id_us(r.times.id_us);
  t->set_muscles_us(r.times.muscles_us), t->set_muscle_iterations(r.muscle_iterations);
  t->set_ekf_d_us(r.times.ekf_d_us);
  for (int i = 0; i < r.num_events; ++i) {
    const biomech::GaitEvent& e = r.events[i];
    v1::GaitEvent* g = f->add_gait_events();
    g->set_side(e.side);
    g->set_kind(e.kind == biomech::GaitEventKind::kFootStrike ? v1::GaitEvent::FOOT_STRIKE : v1::GaitEvent::FOOT_OFF);
    g->set_source(e.source == biomech::GaitEventSource::kPlate ? v1::GaitEvent::PLATE : v1::GaitEvent::KINEMATIC);
    g->set_time(e.time);
  }
  for (int i = 0; i < r.num_strides; ++i) {
    const biomech::GaitStride& s = r.strides[i];
    v1::GaitStride* g = f->add_gait_strides();
    g->set_side(s.side), g->set_complete(s.complete);
    g->set_strike(s.strike), g->set_foot_off(s.foot_off), g->set_next_strike(s.complete ? s.next_strike : 0);
    g->set_kinetics_measured(s.kinetics_measured);
    auto fl = [](double v) { return static_cast<float>(v); };
    g->set_stance_time(fl(s.stance_time)), g->set_kam_first(fl(s.kam_first)), g->set_kam_second(fl(s.kam_second));
    g->set_knee_extensor_moment(fl(s.knee_extensor_moment));
    g->set_ankle_plantarflexor_moment(fl(s.ankle_plantarflexor_moment)), g->set_ankle_power(fl(s.ankle_power));
    g->set_loading_rate(fl(s.loading_rate)), g->set_hip_extension(fl(s.hip_extension));
    g->set_stride_time(fl(s.stride_time)), g->set_step_time(fl(s.step_time)), g->set_cadence(fl(s.cadence));
    g->set_stance_pct(fl(s.stance_pct)), g->set_swing_pct(fl(s.swing_pct));
    g->set_double_support_pct(fl(s.double_support_pct)), g->set_stride_length(fl(s.stride_length));
    g->set_step_length(fl(s.step_length)), g->set_step_width(fl(s.step_width)), g->set_speed(fl(s.speed));
    g->set_knee_flexion_swing(fl(s.knee_flexion_swing));
    if (s.implausible) g->set_implausible(s.implausible);
    g->set_not_attributable(s.not_attributable);
  }
}

}  // namespace myolive::pipeline
