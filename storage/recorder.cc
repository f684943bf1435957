#include "storage/recorder.h"

#include <algorithm>
#include <cmath>

namespace myolive::storage {

void CompactForStorage(v1::Frame* f) {
  f->clear_body_positions(), f->clear_body_rotations(), f->clear_markers();
  f->clear_muscle_points(), f->clear_muscle_point_counts(), f->clear_points();
  // Activations (a third of a frame as floats) as 16-bit fractions, when they are in [0, 1].
  const auto& a = f->muscle_activations();
  if (a.empty() || !std::all_of(a.begin(), a.end(), [](float v) { return v >= 0 && v <= 1; })) return;
  std::string packed(2 * a.size(), '\0');
  for (int i = 0; i < a.size(); ++i) {
    const auto q = static_cast<uint16_t>(std::lround(a[i] * 65535.0));
    packed[2 * i] = static_cast<char>(q & 0xff), packed[2 * i + 1] = static_cast<char>(q >> 8);
  }
  f->set_muscle_activations_u16(std::move(packed));
  f->clear_muscle_activations();
}

void ExpandFromStorage(v1::Frame* f) {
  const std::string& p = f->muscle_activations_u16();
  if (p.empty()) return;
  f->clear_muscle_activations();
  for (size_t i = 0; i + 1 < p.size(); i += 2)
    f->add_muscle_activations(static_cast<float>((static_cast<uint8_t>(p[i]) | static_cast<uint8_t>(p[i + 1]) << 8) / 65535.0));
  f->clear_muscle_activations_u16();
}

namespace {
// A trial's totals from its frames, and state 'done' (a finished or interrupted recording).
void Close(Database& db, int64_t trial, const std::string& settings_json) {
  Statement s = db.Prepare(
      "UPDATE trials SET frames = (SELECT count(*) FROM result_frames WHERE trial_id = ?1), "
      "started = (SELECT min(time) FROM raw_frames WHERE trial_id = ?1), "
      "ended = (SELECT max(time) FROM raw_frames WHERE trial_id = ?1), state = 'done', "
      "settings = CASE WHEN ?2 = '' THEN settings ELSE ?2 END WHERE id = ?1");
  s.Bind(1, trial).Bind(2, settings_json).Step();
}
}  // namespace

Recorder::Recorder(const std::string& path, size_t memory_budget, int batch_ms)
    : db_(path), budget_(memory_budget), batch_ms_(batch_ms) {
  // Recordings a crash interrupted: closed with what reached the disk, and said so.
  std::vector<int64_t> open;
  Statement s = db_.Prepare("SELECT id FROM trials WHERE state = 'recording'");
  while (s.Step()) open.push_back(s.Int(0));
  for (int64_t t : open) {
    Close(db_, t, "");
    Statement e = db_.Prepare("INSERT INTO events (trial_id, kind, message) VALUES (?, 'interrupted', ?)");
    e.Bind(1, t).Bind(2, std::string_view("the server stopped while recording; the trial ends with its last stored frame")).Step();
  }
  thread_ = std::thread([this] { Loop(); });
}

Recorder::~Recorder() {
  Stop();
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

int64_t Recorder::Start(const TrialSpec& spec) {
  if (recording()) throw DatabaseError("already recording trial " + std::to_string(trial_));
  int64_t trial = 0;
  db_.Transaction([&] {
    int64_t subject = 0;
    if (!spec.subject_code.empty()) {
      Statement s = db_.Prepare("SELECT id FROM subjects WHERE code = ?");
      s.Bind(1, spec.subject_code);
      if (!s.Step()) throw DatabaseError("no subject " + spec.subject_code);
      subject = s.Int(0);
    }
    Statement ses = db_.Prepare("INSERT INTO sessions (subject_id, operator) VALUES (?, ?)");
    if (subject) ses.Bind(1, subject); else ses.BindNull(1);
    ses.Bind(2, spec.operator_name).Step();
    const int64_t session = db_.LastInsertId();
    Statement t = db_.Prepare(
        "INSERT INTO trials (session_id, name, camera_rate, filter, settings, model_hash, state) "
        "VALUES (?, ?, ?, ?, ?, ?, 'recording')");
    t.Bind(1, session).Bind(2, spec.name).Bind(3, spec.camera_rate).Bind(4, spec.filter)
        .Bind(5, spec.settings).Bind(6, spec.model_hash).Step();
    trial = db_.LastInsertId();
  });
  committed_ = 0;
  trial_ = trial;
  return trial;
}

void Recorder::Stop(const std::string& settings_json) {
  const int64_t trial = trial_.exchange(0);
  if (!trial) return;
  std::unique_lock<std::mutex> lock(mu_);
  flush_ = true;
  cv_.notify_all();
  flushed_.wait(lock, [&] { return !flush_; });
  lock.unlock();
  Close(db_, trial, settings_json);
}

RecorderStats Recorder::stats() const {
  return {trial_, committed_, dropped_, batches_, bytes_};
}

void Recorder::Push(const v1::RawFrame& raw, std::shared_ptr<const std::string> result) {
  const int64_t trial = trial_;
  if (!trial) return;
  std::string bytes = raw.SerializeAsString();
  const size_t size = bytes.size() + (result ? result->size() : 0);
  std::lock_guard<std::mutex> lock(mu_);
  if (queued_bytes_ + size > budget_) {
    if (gap_count_++ == 0) gap_first_ = raw.number();
    ++dropped_;
    return;
  }
  queued_bytes_ += size;
  queue_.push_back({trial, raw.number(), raw.time(), std::move(bytes), std::move(result)});
}

void Recorder::Loop() {
  std::vector<Item> batch;
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait_for(lock, std::chrono::milliseconds(batch_ms_), [&] { return stop_ || flush_; });
    batch.swap(queue_);
    queued_bytes_ = 0;
    const uint64_t gap_first = gap_first_, gap_count = gap_count_;
    gap_count_ = 0;
    const bool flush = flush_, stop = stop_;
    lock.unlock();
    if (gap_count && !batch.empty()) {
      Statement e = db_.Prepare("INSERT INTO events (trial_id, kind, message) VALUES (?, 'gap', ?)");
      e.Bind(1, batch.front().trial)
          .Bind(2, std::to_string(gap_count) + " frames from number " + std::to_string(gap_first) +
                       " were not recorded: the disk could not keep up")
          .Step();
    }
    if (!batch.empty()) Write(&batch);
    lock.lock();
    if (flush) {
      flush_ = false;
      flushed_.notify_all();
    }
    if (stop && queue_.empty()) return;
  }
}

void Recorder::Write(std::vector<Item>* batch) {
  uint64_t bytes = 0;
  db_.Transaction([&] {
    Statement raw = db_.Prepare("INSERT INTO raw_frames (trial_id, number, time, data) VALUES (?, ?, ?, ?)");
    Statement res = db_.Prepare("INSERT INTO result_frames (trial_id, number, time, data) VALUES (?, ?, ?, ?)");
    v1::ServerMessage m;
    std::string compact;
    for (const Item& it : *batch) {
      raw.Bind(1, it.trial).Bind(2, static_cast<int64_t>(it.number)).Bind(3, it.time)
          .BindBlob(4, it.raw.data(), it.raw.size());
      raw.Step();
      raw.Reset();
      // Compact: what the model recomputes from z is left out. Under its own number: the
      // EKF-D's smoother reports a frame a few frames after its raw one.
      if (!it.result || !m.ParseFromString(*it.result) || !m.has_frame()) continue;
      v1::Frame* f = m.mutable_frame();
      CompactForStorage(f);
      f->SerializeToString(&compact);
      res.Bind(1, it.trial).Bind(2, static_cast<int64_t>(f->number())).Bind(3, f->time())
          .BindBlob(4, compact.data(), compact.size());
      res.Step();
      res.Reset();
      bytes += it.raw.size() + compact.size();
    }
  });
  committed_ += batch->size();
  bytes_ += bytes;
  ++batches_;
  batch->clear();
}

}  // namespace myolive::storage
