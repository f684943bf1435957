#include "server/api/shared_state.h"

#include <algorithm>

namespace myolive::api {

SharedState::SharedState(pipeline::Runtime* rt, const ServerOptions& o)
    : runtime(rt), options(o), logins(o.login_limits),
      live(rt, o.recorder, [this](const std::string& kind, const std::string& message) { Event(kind, message); }) {}

void SharedState::Join(LiveClient* c) {
  std::lock_guard<std::mutex> lock(mu_);
  sessions_.insert(c);
}

void SharedState::Leave(LiveClient* c) {
  std::lock_guard<std::mutex> lock(mu_);
  sessions_.erase(c);
}

void SharedState::Broadcast(std::shared_ptr<const std::string> msg, Clock::time_point arrival) {
  std::lock_guard<std::mutex> lock(mu_);
  for (LiveClient* s : sessions_) s->Send(msg, arrival);
}

void SharedState::Event(const std::string& kind, const std::string& message) {
  v1::ServerMessage m;
  m.mutable_event()->set_kind(kind);
  m.mutable_event()->set_message(message);
  Broadcast(std::make_shared<const std::string>(m.SerializeAsString()));
}

void SharedState::AddLatency(float us) {
  std::lock_guard<std::mutex> lock(latency_mu_);
  latency_us_[latency_count_++ % latency_us_.size()] = us;
}

v1::Status SharedState::Status() {
  v1::Status s;
  if (runtime) {
    s = runtime->status();
  } else {
    s.set_server_version(pipeline::kServerVersion);
    s.set_review(true);
    s.set_source("none: a review server");
  }
  if (const storage::Archiver* a = options.archiver) *s.mutable_archive() = a->status();
  {
    std::lock_guard<std::mutex> lock(mu_);
    s.set_clients(sessions_.size());
  }
  s.set_client_frames_dropped(dropped_);
  std::vector<float> l;
  {
    std::lock_guard<std::mutex> lock(latency_mu_);
    l.assign(latency_us_.begin(), latency_us_.begin() + std::min(latency_count_, latency_us_.size()));
  }
  if (!l.empty()) {
    std::sort(l.begin(), l.end());
    s.set_send_latency_median_us(l[l.size() / 2]);
    s.set_send_latency_p99_us(l[std::min(l.size() - 1, static_cast<size_t>(0.99 * l.size()))]);
  }
  s.set_calibrations_stored(live.calibrations_stored());
  if (storage::Recorder* r = options.recorder) {
    const storage::RecorderStats rs = r->stats();
    s.set_recording(rs.trial_id != 0);
    s.set_trial_id(rs.trial_id);
    s.set_recorded_frames(rs.committed);
    s.set_recording_dropped(rs.dropped);
  }
  return s;
}

}  // namespace myolive::api
