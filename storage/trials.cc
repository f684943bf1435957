#include "storage/trials.h"

#include <algorithm>

#include "storage/recorder.h"

#include <stdexcept>

namespace myolive::storage {

namespace {
std::string Like(const std::string& s) {  // LIKE pattern for a literal substring
  std::string o = "%";
  for (char c : s) {
    if (c == '%' || c == '_' || c == '\\') o += '\\';
    o += c;
  }
  return o + "%";
}

void FillTrial(const Statement& s, v1::TrialRecord* t) {
  t->set_id(s.Int(0));
  t->set_session_id(s.Int(1));
  t->set_name(s.Text(2));
  t->set_started(s.Double(3));
  t->set_ended(s.Double(4));
  t->set_camera_rate(s.Double(5));
  t->set_filter(s.Text(6));
  t->set_settings(s.Text(7));
  t->set_frames(static_cast<uint64_t>(s.Int(8)));
  t->set_subject_code(s.Text(9));
  t->set_created(s.Text(10));
  t->set_source_trial(s.Int(11));
  t->set_state(s.Text(12));
}

constexpr const char* kTrialColumns =
    "SELECT trials.id, trials.session_id, trials.name, coalesce(trials.started, 0), "
    "coalesce(trials.ended, 0), coalesce(trials.camera_rate, 0), trials.filter, trials.settings, "
    "trials.frames, coalesce(subjects.code, ''), trials.created, coalesce(trials.source_trial, 0), "
    "trials.state FROM trials "
    "JOIN sessions ON sessions.id = trials.session_id "
    "LEFT JOIN subjects ON subjects.id = sessions.subject_id ";
}  // namespace

v1::SubjectList ListSubjects(Database& db, const std::string& code) {
  v1::SubjectList out;
  Statement s = db.Prepare(
      "SELECT id, code, coalesce(mass, 0), coalesce(height, 0), notes, created FROM subjects "
      "WHERE lower(code) LIKE lower(?) ESCAPE '\\' ORDER BY code");
  s.Bind(1, Like(code));
  while (s.Step()) {
    v1::SubjectRecord* r = out.add_subjects();
    r->set_id(s.Int(0)), r->set_code(s.Text(1)), r->set_mass(s.Double(2)), r->set_height(s.Double(3));
    r->set_notes(s.Text(4)), r->set_created(s.Text(5));
  }
  return out;
}

v1::SubjectRecord AddSubject(Database& db, const v1::SubjectRecord& r) {
  if (r.code().empty() || r.code().size() > 64) throw std::invalid_argument("a subject code has 1 to 64 characters");
  Statement s = db.Prepare("INSERT INTO subjects (code, mass, height, notes) VALUES (?, ?, ?, ?)");
  s.Bind(1, r.code()).Bind(2, r.mass()).Bind(3, r.height()).Bind(4, r.notes());
  try {
    s.Step();
  } catch (const DatabaseError&) {
    throw DatabaseError("subject " + r.code() + " exists already");
  }
  return *FindSubject(db, r.code());
}

std::optional<v1::SubjectRecord> FindSubject(Database& db, const std::string& code) {
  Statement s = db.Prepare(
      "SELECT id, code, coalesce(mass, 0), coalesce(height, 0), notes, created FROM subjects WHERE code = ?");
  s.Bind(1, code);
  if (!s.Step()) return std::nullopt;
  v1::SubjectRecord r;
  r.set_id(s.Int(0)), r.set_code(s.Text(1)), r.set_mass(s.Double(2)), r.set_height(s.Double(3));
  r.set_notes(s.Text(4)), r.set_created(s.Text(5));
  return r;
}

void StoreCalibration(Database& db, const std::string& code, const v1::Subject& c) {
  const auto subject = FindSubject(db, code);
  if (!subject) throw DatabaseError("no subject " + code);
  const std::string blob = c.SerializeAsString();
  Statement s = db.Prepare(
      "INSERT INTO calibrations (subject_id, subject, model, model_version, protocol) VALUES (?, ?, ?, '', ?)");
  s.Bind(1, subject->id()).BindBlob(2, blob.data(), blob.size()).Bind(3, c.model()).Bind(4, c.protocol());
  s.Step();
}

std::optional<v1::Subject> LatestCalibration(Database& db, const std::string& code) {
  Statement s = db.Prepare(
      "SELECT calibrations.subject FROM calibrations JOIN subjects ON subjects.id = calibrations.subject_id "
      "WHERE subjects.code = ? ORDER BY calibrations.id DESC LIMIT 1");
  s.Bind(1, code);
  if (!s.Step()) return std::nullopt;
  v1::Subject c;
  if (!c.ParseFromString(s.Blob(0))) throw DatabaseError("subject " + code + ": a corrupt calibration");
  return c;
}

int CountCalibrations(Database& db, const std::string& code) {
  Statement s = db.Prepare(
      "SELECT count(*) FROM calibrations JOIN subjects ON subjects.id = calibrations.subject_id WHERE subjects.code = ?");
  s.Bind(1, code);
  s.Step();
  return static_cast<int>(s.Int(0));
}

v1::SessionList ListSessions(Database& db, const std::string& subject_code) {
  v1::SessionList out;
  Statement s = db.Prepare(
      "SELECT sessions.id, coalesce(subjects.code, ''), sessions.operator, sessions.notes, sessions.created "
      "FROM sessions LEFT JOIN subjects ON subjects.id = sessions.subject_id "
      "WHERE ?1 = '' OR subjects.code = ?1 ORDER BY sessions.id DESC");
  s.Bind(1, subject_code);
  while (s.Step()) {
    v1::SessionRecord* r = out.add_sessions();
    r->set_id(s.Int(0)), r->set_subject_code(s.Text(1)), r->set_operator_(s.Text(2));
    r->set_notes(s.Text(3)), r->set_created(s.Text(4));
  }
  return out;
}

v1::TrialList ListTrials(Database& db, const TrialFilter& f) {
  v1::TrialList out;
  Statement s = db.Prepare(std::string(kTrialColumns) +
                           "WHERE (?1 = 0 OR trials.session_id = ?1) AND lower(trials.name) LIKE lower(?2) ESCAPE '\\' "
                           "AND (?3 = '' OR subjects.code = ?3) ORDER BY trials.id DESC LIMIT ?4");
  s.Bind(1, f.session_id).Bind(2, Like(f.name)).Bind(3, f.subject_code).Bind(4, static_cast<int64_t>(f.limit));
  while (s.Step()) FillTrial(s, out.add_trials());
  return out;
}

std::optional<v1::TrialRecord> GetTrial(Database& db, int64_t id) {
  Statement s = db.Prepare(std::string(kTrialColumns) + "WHERE trials.id = ?");
  s.Bind(1, id);
  if (!s.Step()) return std::nullopt;
  v1::TrialRecord t;
  FillTrial(s, &t);
  Statement e = db.Prepare("SELECT kind, message, coalesce(time, 0) FROM events WHERE trial_id = ? ORDER BY id");
  e.Bind(1, id);
  while (e.Step()) {
    v1::Event* ev = t.add_events();
    ev->set_kind(e.Text(0)), ev->set_message(e.Text(1)), ev->set_time(e.Double(2));
  }
  return t;
}

namespace {
template <class Message>
std::vector<Message> ReadFrames(Database& db, const char* table, int64_t trial, double from, double to,
                                int limit, int64_t after) {
  std::vector<Message> out;
  if (from > -1e300) {  // start at the range's first frame (time index), not the trial's first
    Statement first = db.Prepare(std::string("SELECT number FROM ") + table +
                                 " WHERE trial_id = ? AND time >= ? ORDER BY time LIMIT 1");
    first.Bind(1, trial).Bind(2, from);
    if (!first.Step()) return out;
    after = std::max(after, first.Int(0) - 1);
  }
  Statement s = db.Prepare(std::string("SELECT data FROM ") + table +
                           " WHERE trial_id = ? AND number > ? AND time >= ? AND time <= ? ORDER BY number LIMIT ?");
  s.Bind(1, trial).Bind(2, after).Bind(3, from).Bind(4, to).Bind(5, static_cast<int64_t>(limit));
  while (s.Step()) {
    out.emplace_back();
    if (!out.back().ParseFromString(s.Blob(0)))
      throw DatabaseError("trial " + std::to_string(trial) + ": a corrupt row in " + table);
  }
  return out;
}
}  // namespace

bool DeleteTrial(Database& db, int64_t id) {
  bool found = false;
  db.Transaction([&] {
    Statement s = db.Prepare("DELETE FROM trials WHERE id = ?");
    s.Bind(1, id);
    s.Step();
    found = db.Changes() > 0;
  });
  return found;
}

std::vector<v1::Frame> ReadResultFrames(Database& db, int64_t trial, double from, double to, int limit,
                                        int64_t after) {
  std::vector<v1::Frame> frames = ReadFrames<v1::Frame>(db, "result_frames", trial, from, to, limit, after);
  for (v1::Frame& f : frames) ExpandFromStorage(&f);
  return frames;
}

std::vector<v1::RawFrame> ReadRawFrames(Database& db, int64_t trial, double from, double to, int limit,
                                        int64_t after) {
  return ReadFrames<v1::RawFrame>(db, "raw_frames", trial, from, to, limit, after);
}

}  // namespace myolive::storage
