#include "server/api/live_service.h"

#include "server/api/http_util.h"
#include "server/pipeline/calibration.h"
#include "storage/trials.h"

namespace myolive::api {

LiveService::LiveService(pipeline::Runtime* runtime, storage::Recorder* recorder, Event event)
    : runtime_(runtime), recorder_(recorder), event_(std::move(event)) {}

LiveService::Answer LiveService::Command(const v1::Command& c, const storage::User& user, storage::Database* db) {
  if (c.has_reinitialize()) {
    runtime_->Reinitialize();
    event_("reinitialized", "by " + user.name);
    return {200, "{}"};
  }
  if (c.has_start_recording() || c.has_stop_recording()) {
    if (!recorder_) return {409, "this server records nothing: start it with a database (--db)"};
    try {
      if (c.has_start_recording()) {
        storage::TrialSpec spec;
        spec.name = c.start_recording().trial_name().empty() ? "trial" : c.start_recording().trial_name();
        spec.operator_name = user.name;
        {
          std::lock_guard<std::mutex> lock(mu_);
          spec.subject_code = chosen_subject_;
        }
        spec.camera_rate = runtime_->camera_rate();
        spec.filter = pipeline::ToString(runtime_->filter());
        spec.settings = Json(runtime_->settings());
        const int64_t id = recorder_->Start(spec);
        if (db) storage::Audit(*db, user.name, "recording_started", "trial " + std::to_string(id));
        event_("recording_started", "trial " + std::to_string(id) + " \"" + spec.name + "\" by " + user.name);
        return {200, "{\"trialId\":\"" + std::to_string(id) + "\"}"};
      }
      const int64_t id = recorder_->stats().trial_id;
      if (!id) return {409, "not recording"};
      recorder_->Stop(Json(runtime_->settings()));
      if (db) storage::Audit(*db, user.name, "recording_stopped", "trial " + std::to_string(id));
      event_("recording_stopped", "trial " + std::to_string(id));
      return {200, "{\"trialId\":\"" + std::to_string(id) + "\"}"};
    } catch (const storage::DatabaseError& e) {
      return {409, e.what()};
    }
  }
  if (c.has_choose_subject() || c.has_recalibrate()) {
    if (!db) return {409, "this server stores no subjects: start it with a database (--db)"};
    if (c.has_recalibrate()) {
      runtime_->Recalibrate();
      storage::Audit(*db, user.name, "recalibrate", runtime_->status().subject());
      event_("recalibrating", "by " + user.name);
      return {200, "{}"};
    }
    const std::string& code = c.choose_subject().code();
    const auto subject = storage::FindSubject(*db, code);
    if (!subject) return {404, "no subject " + code + " (create it: POST /api/v1/subjects)"};
    std::optional<biomech::Model> calibrated;
    if (const auto cal = storage::LatestCalibration(*db, code)) {
      calibrated = runtime_->reference();
      try {
        v1::Subject s = *cal;
        if (subject->mass() > 0) s.set_mass(subject->mass());
        pipeline::ApplySubject(s, &*calibrated);
      } catch (const std::runtime_error& e) {  // e.g. another protocol: scale anew
        calibrated.reset();
        event_("calibration_unusable", e.what());
      }
    }
    const bool stored = calibrated.has_value();
    runtime_->ChooseSubject(code, subject->mass(), std::move(calibrated));
    {
      std::lock_guard<std::mutex> lock(mu_);
      chosen_subject_ = code;
    }
    storage::Audit(*db, user.name, "choose_subject", code);
    event_("subject_chosen", code + (stored ? ": stored calibration" : ": to be scaled"));
    return {200, std::string("{\"calibration\":\"") + (stored ? "stored" : "to be scaled") + "\"}"};
  }
  return {400, "an empty command"};
}

void LiveService::StoreNewCalibrations(storage::Database& db) {
  const pipeline::Runtime::Calibration c = runtime_->last_calibration();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (c.generation <= stored_generation_ || c.subject.empty()) return;
    stored_generation_ = c.generation;
  }
  try {
    storage::StoreCalibration(db, c.subject, c.calibration);
    storage::Audit(db, "server", "calibration_stored", c.subject);
    ++calibrations_stored_;
    event_("calibration_stored", c.subject);
  } catch (const storage::DatabaseError& e) {
    event_("calibration_not_stored", e.what());
  }
}

}  // namespace myolive::api
