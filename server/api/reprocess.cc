#include "server/api/reprocess.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <stdexcept>

#include "server/pipeline/frame_loop.h"
#include "storage/recorder.h"
#include "storage/trials.h"
#include "storage/users.h"

namespace myolive::api {

Reprocessor::Reprocessor(std::string db_path, const biomech::Model& reference)
    : path_(std::move(db_path)), reference_(reference) {}

Reprocessor::~Reprocessor() {
  if (thread_.joinable()) thread_.join();
}

int64_t Reprocessor::Start(int64_t source, const ReprocessOptions& o, const std::string& user) {
  if (o.filter != "ekf-k" && o.filter != "reference" && o.filter != "ekf-d")
    throw std::invalid_argument("filter takes ekf-k, reference or ekf-d");
  if (o.filter == "ekf-d" && reference_.force_plates.empty())
    throw std::invalid_argument("the EKF-D needs force plates; this server's model has none");
  if (!(o.sigma_w2 >= 0 && o.sigma_w2 < 1e9) || !(o.subject_mass >= 0 && o.subject_mass < 500))
    throw std::invalid_argument("implausible sigma_w2 or subject_mass");
  if (busy_.exchange(true)) throw std::runtime_error("a reprocessing is running; wait for it");
  if (thread_.joinable()) thread_.join();
  int64_t target = 0;
  try {
    storage::Database db(path_);
    const auto t = storage::GetTrial(db, source);
    if (!t) throw std::invalid_argument("no trial " + std::to_string(source));
    const int64_t raw_trial = t->source_trial() ? t->source_trial() : source;
    db.Transaction([&] {
      storage::Statement s = db.Prepare(
          "INSERT INTO trials (session_id, name, camera_rate, filter, settings, model_hash, source_trial, state) "
          "SELECT session_id, name || ' (reprocessed, ' || CAST(? AS TEXT) || ')', camera_rate, CAST(? AS TEXT), "
          "settings, model_hash, CAST(? AS BIGINT), "
          "'processing' FROM trials WHERE id = ?");
      s.Bind(1, o.filter).Bind(2, o.filter).Bind(3, raw_trial).Bind(4, source).Step();
      target = db.LastInsertId();
    });
    storage::Audit(db, user, "reprocess", "trial " + std::to_string(source) + " → " + std::to_string(target));
    thread_ = std::thread([this, raw_trial, target, o] { Run(raw_trial, target, o); });
  } catch (...) {
    busy_ = false;
    throw;
  }
  return target;
}

void Reprocessor::Run(int64_t source, int64_t target, ReprocessOptions o) {
  storage::Database db(path_);
  try {
    const auto t = storage::GetTrial(db, target);
    v1::TrialSettings settings;
    (void)google::protobuf::util::JsonStringToMessage(t->settings(), &settings);
    pipeline::TrackerOptions opt;
    opt.subject_mass = o.subject_mass > 0 ? o.subject_mass : settings.subject_mass();
    if (o.filter == "reference") {  // the paper's offline reference settings (process --filter reference)
      opt.ekf.order = 2, opt.ekf.sigma_m2 = 1e-6, opt.ekf.sigma_w2 = 1, opt.reboot_nis = INFINITY;
    }
    if (o.filter == "ekf-d") {
      opt.filter = pipeline::TrackerFilter::kEkfD, opt.rate = t->camera_rate();
    }
    if (o.sigma_w2 > 0) opt.ekf.sigma_w2 = o.sigma_w2;
    pipeline::FrameLoop loop(reference_, opt);
    storage::Statement insert = db.Prepare(
        "INSERT INTO result_frames (trial_id, number, time, data) VALUES (?, ?, ?, ?)");
    storage::Statement progress = db.Prepare("UPDATE trials SET frames = ? WHERE id = ?");
    int64_t done = 0, last_number = -1;
    double first_time = NAN, last_time = NAN;
    pipeline::SourceFrame in;
    v1::Frame f;
    std::string bytes;
    constexpr int kChunk = 500;
    // A reported result frame under its own number (the EKF-D's smoother reports frames late).
    auto store = [&](const pipeline::FrameResult& fr) {
      if (!fr.reported) return;
      storage::CompactForStorage(&f);
      f.SerializeToString(&bytes);
      insert.Bind(1, target).Bind(2, static_cast<int64_t>(fr.number)).Bind(3, fr.time)
          .BindBlob(4, bytes.data(), bytes.size());
      insert.Step();
      insert.Reset();
    };
    while (true) {  // chunks of raw frames by number, one transaction each
      const std::vector<v1::RawFrame> raw = storage::ReadRawFrames(db, source, -1e300, 1e300, kChunk, last_number);
      if (raw.empty()) break;
      db.Transaction([&] {
        for (const v1::RawFrame& r : raw) {
          pipeline::DecodeRawFrame(r, &in);
          store(loop.Step(r.number(), in, false, &f));
          if (std::isnan(first_time)) first_time = r.time();
          last_time = r.time();
          last_number = static_cast<int64_t>(r.number());
          ++done;
        }
        progress.Bind(1, done).Bind(2, target).Step();
        progress.Reset();
      });
    }
    db.Transaction([&] {  // the frames the smoother still holds
      for (const pipeline::FrameResult* fr = &loop.Flush(&f); fr->reported; fr = &loop.Flush(&f)) store(*fr);
    });
    storage::Statement end = db.Prepare("UPDATE trials SET state = 'done', started = ?, ended = ? WHERE id = ?");
    end.Bind(1, std::isnan(first_time) ? 0.0 : first_time).Bind(2, std::isnan(last_time) ? 0.0 : last_time)
        .Bind(3, target).Step();
  } catch (const std::exception& e) {
    try {
      storage::Statement s = db.Prepare("UPDATE trials SET state = ? WHERE id = ?");
      s.Bind(1, std::string("failed: ") + e.what()).Bind(2, target).Step();
    } catch (...) {
    }
  }
  busy_ = false;
}

}  // namespace myolive::api
