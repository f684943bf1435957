#include "server/pipeline/runtime.h"

#include "server/biomech/body_parameters.h"
#include "server/pipeline/calibration.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <pthread.h>
#include <sched.h>

#include <Eigen/Geometry>

namespace myolive::pipeline {

using Clock = std::chrono::steady_clock;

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

bool RaiseToRealtime(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
}

v1::ModelDrawing MakeDrawing(const biomech::Model& m) {
  v1::ModelDrawing d;
  d.set_name(m.name);
  for (const biomech::Body& b : m.bodies) {
    v1::DrawBody* db = d.add_bodies();
    db->set_name(b.name);
    db->set_parent(b.parent);
    for (int i = 0; i < 3; ++i) db->add_joint(static_cast<float>(b.p_PJ[i]));
    const Eigen::Vector3d k = biomech::BodyScale(b, m.k);
    v1::Shape* s = db->mutable_shape();
    if (b.shape.kind == biomech::Shape::Kind::kCapsule) {
      s->set_kind(v1::Shape::CAPSULE);
      for (int i = 0; i < 3; ++i) s->add_from(k[i] * b.shape.from[i]), s->add_to(k[i] * b.shape.to[i]);
      s->set_radius(b.shape.radius * k.mean());
    } else if (b.shape.kind == biomech::Shape::Kind::kEllipsoid) {
      s->set_kind(v1::Shape::ELLIPSOID);
      for (int i = 0; i < 3; ++i) s->add_from(k[i] * b.shape.from[i]), s->add_radii(k[i] * b.shape.radii[i]);
    }
  }
  for (const auto& mk : m.markers) d.add_marker_names(mk.name), d.add_marker_bodies(mk.body);
  for (const auto& n : m.dof_names) d.add_coordinate_names(n);
  for (const auto& n : biomech::EffortNames(m)) d.add_effort_names(n);
  for (const auto& p : m.force_plates) {
    v1::ForcePlate* fp = d.add_force_plates();
    fp->set_name(p.name);
    for (const auto& c : p.corners)
      for (int i = 0; i < 3; ++i) fp->add_corners(c[i]);
    for (int i = 0; i < 3; ++i) fp->add_origin(p.origin[i]);
  }
  for (int f : m.feet) d.add_feet(m.bodies[f].name);
  for (const auto& mu : m.muscles) {
    d.add_muscle_names(mu.name);
    v1::MuscleDrawing* md = d.add_muscles();
    md->set_name(mu.name);
    md->set_max_isometric_force(static_cast<float>(mu.max_force));
    for (int k = mu.first_point; k < mu.first_point + mu.num_points; ++k) {
      const biomech::MusclePoint& p = m.muscle_points[k];
      Eigen::Vector3d q = p.p_B;
      if (p.moving)
        for (int c = 0; c < 3; ++c) q[c] = p.scale[c] * p.spline[c].Value(0.0);
      md->add_point_bodies(p.body);
      for (int c = 0; c < 3; ++c) md->add_points(static_cast<float>(q[c]));
    }
  }
  for (int j = 0; j < m.num_dofs; ++j) {
    const biomech::Body& b = m.bodies[m.dof_body[j]];
    const bool translation = b.joint == biomech::JointType::kFree && j - b.first_dof < 3;
    d.add_coordinate_units(translation ? "m" : "rad");
    // Efforts: the root's residual force, then moments.
    d.add_effort_units(translation ? "N" : "N*m");
  }
  for (int b : biomech::ReactionBodies(m)) d.add_reaction_joints(m.bodies[b].joint_name);
  d.set_body_mass(biomech::TotalMass(m));
  return d;
}

namespace {
// The EKF-D's step is the camera's.
TrackerOptions WithCameraRate(TrackerOptions o, const FrameSource& source) {
  if (!(o.rate > 0)) o.rate = source.rate();
  return o;
}
}  // namespace

Runtime::Runtime(const biomech::Model& reference, const TrackerOptions& options,
                 std::unique_ptr<FrameSource> source, bool demo)
    : reference_(reference), options_(WithCameraRate(options, *source)), source_(std::move(source)),
      tracker_(std::make_unique<Tracker>(reference, options_)),
      kin_(std::make_unique<biomech::KinematicsWorkspace>(reference)),
      mus_(std::make_unique<biomech::MuscleWorkspace>(reference)), demo_(demo) {
  hello_ = MakeHello(reference_);
}

std::shared_ptr<const std::string> Runtime::MakeHello(const biomech::Model& m) const {
  v1::ServerMessage msg;
  v1::Hello* h = msg.mutable_hello();
  h->set_server_version("myolive 0.1.0");
  *h->mutable_model() = MakeDrawing(m);
  h->set_camera_rate(source_->rate());
  h->set_demo(demo_);
  return std::make_shared<const std::string>(msg.SerializeAsString());
}

Runtime::~Runtime() { Stop(); }

void Runtime::Start(Publish publish) {
  publish_ = std::move(publish);
  running_ = true;
  started_ = Clock::now();
  pipeline_thread_ = std::thread([this] {
    realtime_ = RaiseToRealtime(20);
    PipelineLoop();
  });
  source_thread_ = std::thread([this] { SourceLoop(); });
}

void Runtime::Stop() {
  if (!running_.exchange(false)) return;
  source_->Stop();
  queue_.Close();
  if (source_thread_.joinable()) source_thread_.join();
  if (pipeline_thread_.joinable()) pipeline_thread_.join();
}

void Runtime::SourceLoop() {
  SourceFrame f;
  while (running_ && source_->Next(&f)) {
    f.arrival = Clock::now();
    queue_.Push(f);
  }
}

void FillFrame(const Tracker& tracker, const TrackResult& r, double time, const Eigen::Matrix3Xd& points,
               biomech::KinematicsWorkspace* kin, biomech::MuscleWorkspace* mus_ws, v1::Frame* f) {
  const biomech::Model& m = tracker.model();
  f->set_time(time);
  f->set_state(r.state == TrackState::kTracking ? v1::TRACKING
               : r.rebooted                      ? v1::REBOOTING
               : points.cols() > 0            ? v1::LABELING
                                                 : v1::WAITING_FOR_MARKERS);
  for (int c = 0; c < points.cols(); ++c) {
    if (!points.col(c).allFinite()) continue;
    for (int i = 0; i < 3; ++i) f->add_points(static_cast<float>(points(i, c)));
    f->add_point_labels(c < kMaxInputColumns ? tracker.marker_of_point()[c] : -1);
  }
  if (r.tracked) {
    FillGeometry(m, tracker.z(), kin, mus_ws, f);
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
      if (plate >= 0)
        for (int i = 0; i < 3; ++i) fr->add_cop(static_cast<float>(a.reading[plate].cop_W[i]));
    }
    const biomech::MuscleAnalysis& mus = tracker.muscles();
    for (int i = 0; i < mus.activations().size(); ++i)
      f->add_muscle_activations(static_cast<float>(mus.activations()[i]));
    for (const biomech::JointReactionLoad& jr : mus.reactions()) {
      v1::JointReaction* o = f->add_joint_reactions();
      for (int i = 0; i < 3; ++i)
        o->add_force(static_cast<float>(jr.force_B[i])), o->add_moment(static_cast<float>(jr.moment_B[i]));
    }
    v1::Quality* q = f->mutable_quality();
    q->set_residual_force(static_cast<float>(T.head<3>().norm()));
    q->set_residual_moment(static_cast<float>(T.segment<3>(3).norm()));
  }
  v1::Quality* q = f->mutable_quality();
  if (r.tracked) {
    // Residuals of the labeled points, per segment (FillGeometry left the estimated markers in
    // kin->m). At most kResidualBodies bodies are told apart: no allocation.
    constexpr int kResidualBodies = 64;
    std::array<double, kResidualBodies> ss{};
    std::array<int, kResidualBodies> count{};
    double total = 0;
    int n = 0;
    for (int c = 0; c < points.cols() && c < kMaxInputColumns; ++c) {
      const int mk = tracker.marker_of_point()[c];
      if (mk < 0 || !points.col(c).allFinite()) continue;
      const double e2 = (points.col(c) - kin->m.segment<3>(3 * mk)).squaredNorm();
      total += e2, ++n;
      const int b = m.markers[mk].body;
      if (b < kResidualBodies) ss[b] += e2, ++count[b];
    }
    int worst = -1;
    double worst_rms = 0;
    for (int b = 0; b < std::min(m.num_bodies(), kResidualBodies); ++b)
      if (count[b] && std::sqrt(ss[b] / count[b]) > worst_rms) worst = b, worst_rms = std::sqrt(ss[b] / count[b]);
    q->set_marker_residual(n ? static_cast<float>(std::sqrt(total / n)) : 0.f);
    q->set_worst_segment(worst);
    q->set_worst_segment_residual(static_cast<float>(worst_rms));
    if (r.implausible) {
      q->set_implausible(r.implausible);  // the field keeps its capacity across frames
      q->set_implausible_value(static_cast<float>(r.implausible_value));
    }
    if (tracker.clinical_model())
      for (double a : r.axial) q->add_axial_rotation_deg(static_cast<float>(a));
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
}

void Runtime::Fill(const SourceFrame& in, const TrackResult& r, v1::Frame* f) {
  FillFrame(*tracker_, r, in.time, in.points, kin_.get(), mus_.get(), f);
}

void Runtime::PipelineLoop() {
  SourceFrame in;
  v1::ServerMessage msg;
  while (running_) {
    if (!queue_.Pop(&in, std::chrono::milliseconds(100))) continue;
    std::optional<PendingSubject> change;
    {
      std::lock_guard<std::mutex> lock(latest_mu_);
      change.swap(pending_subject_);
    }
    if (change) {  // a new tracker for the subject (off the hot path: a rare, explicit command)
      if (change->mass > 0) options_.subject_mass = change->mass;
      calibrated_ = std::move(change->calibrated);
      {
        std::lock_guard<std::mutex> lock(latest_mu_);
        subject_ = change->code;
        subject_mass_ = options_.subject_mass;
        from_store_ = calibrated_.has_value();
      }
      tracker_ = std::make_unique<Tracker>(reference_, options_, calibrated_ ? &*calibrated_ : nullptr);
    } else if (reinitialize_.exchange(false)) {
      tracker_ = std::make_unique<Tracker>(reference_, options_, calibrated_ ? &*calibrated_ : nullptr);
    }
    const bool was_scaled = tracker_->scaled();
    const auto t0 = Clock::now();
    const TrackResult& r = tracker_->Step(in.time, in.points, false, in.plates);
    std::shared_ptr<const std::string> new_hello;
    if (r.initialized) new_hello = MakeHello(tracker_->model());  // the scaled model to draw
    if (r.initialized) {  // a new calibration: kept for the trials recorded with it
      std::lock_guard<std::mutex> lock(latest_mu_);
      hello_ = new_hello;
      if (!was_scaled && tracker_->scaled()) {
        calibration_.generation++;
        calibration_.subject = subject_;
        calibration_.calibration = SubjectFromModel(tracker_->model(), subject_, options_.subject_mass);
      }
      settings_.clear_scale_factors();
      for (int i = 0; i < tracker_->model().k.size(); ++i) settings_.add_scale_factors(tracker_->model().k[i]);
      settings_.set_subject_mass(options_.subject_mass);
      settings_.set_model(reference_.name);
      settings_.set_protocol(reference_.protocol);
    }
    state_ = r.state == TrackState::kTracking ? v1::TRACKING : v1::LABELING;
    msg.Clear();
    v1::Frame* f = msg.mutable_frame();
    f->set_number(frames_++);
    Fill(in, r, f);
    const auto t1 = Clock::now();
    f->mutable_timings()->set_pipeline_us(
        std::chrono::duration<float, std::micro>(t1 - t0).count());
    f->set_latency_us(std::chrono::duration<float, std::micro>(t1 - in.arrival).count());
    f->set_arrival_steady_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 in.arrival.time_since_epoch()).count());
    auto bytes = std::make_shared<const std::string>(msg.SerializeAsString());
    {
      std::lock_guard<std::mutex> lock(latest_mu_);
      latest_.Swap(f);
    }
    if (record_) {
      raw_.Clear();
      raw_.set_number(frames_ - 1);
      raw_.set_time(in.time);
      for (int c = 0; c < in.points.cols(); ++c)
        for (int i = 0; i < 3; ++i) raw_.add_points(static_cast<float>(in.points(i, c)));
      for (const biomech::PlateSample& p : in.plates) {
        for (int i = 0; i < 3; ++i) raw_.add_plates(static_cast<float>(p.f_W[i]));
        for (int i = 0; i < 3; ++i) raw_.add_plates(static_cast<float>(p.n_WO[i]));
      }
      record_(raw_, bytes);
    }
    if (publish_ && new_hello) publish_(new_hello, {});
    if (publish_) publish_(std::move(bytes), in.arrival);
  }
}

v1::Status Runtime::status() const {
  v1::Status s;
  s.set_server_version("myolive 0.1.0");
  s.set_state(static_cast<v1::PipelineState>(state_.load()));
  s.set_frames(frames_);
  s.set_frames_dropped(queue_.dropped());
  s.set_uptime(std::chrono::duration<double>(Clock::now() - started_).count());
  s.set_demo(demo_);
  s.set_source(source_->name());
  const SourceStatus src = source_->status();
  s.set_source_connected(src.connected);
  s.set_source_rate(src.rate);
  s.set_source_drops(src.drops);
  s.set_source_errors(src.errors);
  s.set_source_error(src.last_error);
  s.set_realtime(realtime_);
  s.set_filter(ToString(options_.filter));
  std::lock_guard<std::mutex> lock(latest_mu_);
  s.set_subject(subject_);
  s.set_calibration_from_store(from_store_);
  return s;
}

void Runtime::ChooseSubject(const std::string& code, double mass, std::optional<biomech::Model> calibrated) {
  std::lock_guard<std::mutex> lock(latest_mu_);
  pending_subject_ = PendingSubject{code, mass, std::move(calibrated)};
}

void Runtime::Recalibrate() {
  std::lock_guard<std::mutex> lock(latest_mu_);
  pending_subject_ = PendingSubject{subject_, subject_mass_, std::nullopt};
}

Runtime::Calibration Runtime::last_calibration() const {
  std::lock_guard<std::mutex> lock(latest_mu_);
  return calibration_;
}

v1::TrialSettings Runtime::settings() const {
  std::lock_guard<std::mutex> lock(latest_mu_);
  return settings_;
}

v1::Frame Runtime::latest_frame() const {
  std::lock_guard<std::mutex> lock(latest_mu_);
  return latest_;
}

}  // namespace myolive::pipeline
