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

bool RaiseToRealtime(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
}

bool HasClinicalSegments(const biomech::Model& m) {
  try {
    biomech::MakeClinicalModel(m);
    return true;
  } catch (const std::invalid_argument&) {
    return false;
  }
}

google::protobuf::RepeatedPtrField<v1::ClinicalVariable> ClinicalVariablesMessage() {
  google::protobuf::RepeatedPtrField<v1::ClinicalVariable> out;
  for (const biomech::ClinicalVariable& c : biomech::ClinicalVariables()) {
    v1::ClinicalVariable* v = out.Add();
    v->set_id(c.id), v->set_name(c.name), v->set_unit(c.unit), v->set_joint(c.joint), v->set_kind(c.kind);
    v->set_sign(c.sign);
  }
  return out;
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
      loop_(reference, options_), demo_(demo) {
  hello_ = MakeHello(reference_);
}

std::shared_ptr<const std::string> Runtime::MakeHello(const biomech::Model& m) const {
  v1::ServerMessage msg;
  v1::Hello* h = msg.mutable_hello();
  h->set_server_version(kServerVersion);
  *h->mutable_model() = MakeDrawing(m);
  h->set_camera_rate(source_->rate());
  h->set_demo(demo_);
  if (HasClinicalSegments(m)) *h->mutable_clinical() = ClinicalVariablesMessage();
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
      loop_.Reset(options_, calibrated_ ? &*calibrated_ : nullptr);
    } else if (reinitialize_.exchange(false)) {
      loop_.Reset(options_, calibrated_ ? &*calibrated_ : nullptr);
    }
    const Tracker& tracker = loop_.tracker();
    const bool was_scaled = tracker.scaled();
    const auto t0 = Clock::now();
    msg.Clear();
    v1::Frame* f = msg.mutable_frame();
    const uint64_t number = frames_++;
    const FrameResult& r = loop_.Step(number, in, false, f);
    // The subject scaled at this input (with the EKF-D's smoother its frame is reported later):
    // its calibration, kept for the trials recorded with it.
    const bool just_scaled = !was_scaled && tracker.scaled();
    std::shared_ptr<const std::string> new_hello;
    if (r.initialized || just_scaled) {
      new_hello = MakeHello(tracker.model());  // the scaled model to draw
      std::lock_guard<std::mutex> lock(latest_mu_);
      hello_ = new_hello;
      if (just_scaled) {
        calibration_.generation++;
        calibration_.subject = subject_;
        calibration_.calibration = SubjectFromModel(tracker.model(), subject_, options_.subject_mass);
      }
      settings_.clear_scale_factors();
      for (int i = 0; i < tracker.model().k.size(); ++i) settings_.add_scale_factors(tracker.model().k[i]);
      settings_.set_subject_mass(options_.subject_mass);
      settings_.set_model(reference_.name);
      settings_.set_protocol(reference_.protocol);
    }
    // No frame reported (the EKF-D's smoother holds the first back): the raw one is recorded alone.
    std::shared_ptr<const std::string> bytes;
    if (r.reported) {
      state_ = r.state == TrackState::kTracking ? v1::TRACKING : v1::LABELING;
      const auto t1 = Clock::now();
      f->mutable_timings()->set_pipeline_us(std::chrono::duration<float, std::micro>(t1 - t0).count());
      // From the reported frame's arrival (a held-back frame's is earlier than this input's).
      f->set_latency_us(std::chrono::duration<float, std::micro>(t1 - r.arrival).count());
      f->set_arrival_steady_ns(
          std::chrono::duration_cast<std::chrono::nanoseconds>(r.arrival.time_since_epoch()).count());
      bytes = std::make_shared<const std::string>(msg.SerializeAsString());
      std::lock_guard<std::mutex> lock(latest_mu_);
      latest_.Swap(f);
    }
    if (record_) {
      EncodeRawFrame(number, in, &raw_);
      record_(raw_, bytes);
    }
    if (!r.reported) continue;
    if (publish_ && new_hello) publish_(new_hello, {});
    if (publish_) publish_(std::move(bytes), r.arrival);
  }
}

v1::Status Runtime::status() const {
  v1::Status s;
  s.set_server_version(kServerVersion);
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
