#include "storage/archive.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <iostream>

namespace myolive::storage {

namespace {

// Binds the columns of `from`'s row to `to`'s parameters first, first + 1, …, by kind: 'i'
// integer, 'd' real, 't' text, 'b' blob; NULL stays NULL.
void CopyRow(const Statement& from, std::string_view kinds, Statement& to, int first = 1) {
  for (int c = 0; c < static_cast<int>(kinds.size()); ++c) {
    const int p = first + c;
    if (from.IsNull(c)) {
      to.BindNull(p);
      continue;
    }
    switch (kinds[c]) {
      case 'i': to.Bind(p, from.Int(c)); break;
      case 'd': to.Bind(p, from.Double(c)); break;
      case 't': to.Bind(p, from.Text(c)); break;
      default: {
        const std::string b = from.Blob(c);
        to.BindBlob(p, b.data(), b.size());
      }
    }
  }
}

std::optional<int64_t> IdByOrigin(Database& db, const char* table, const std::string& origin) {
  Statement s = db.Prepare(std::string("SELECT id FROM ") + table + " WHERE origin = ?");
  s.Bind(1, origin);
  if (!s.Step()) return std::nullopt;
  return s.Int(0);
}

// Lab subject `lab_subject` (with its calibrations) in the archive, matched by code: its id there.
int64_t PushSubject(Database& lab, Database& archive, int64_t lab_subject, const std::string& origin) {
  Statement s = lab.Prepare("SELECT code, mass, height, notes, created FROM subjects WHERE id = ?");
  s.Bind(1, lab_subject);
  if (!s.Step()) throw DatabaseError("archive: the lab's subject " + std::to_string(lab_subject) + " is missing");
  const std::string code = s.Text(0);
  Statement add = archive.Prepare(
      "INSERT INTO subjects (code, mass, height, notes, created) VALUES (?, ?, ?, ?, ?) ON CONFLICT (code) DO NOTHING");
  CopyRow(s, "tddtt", add);
  add.Step();
  Statement find = archive.Prepare("SELECT id FROM subjects WHERE code = ?");
  if (!find.Bind(1, code).Step()) throw DatabaseError("archive: subject " + code + " is missing just after its insert");
  const int64_t id = find.Int(0);
  Statement c = lab.Prepare(
      "SELECT id, subject, model, model_version, protocol, created FROM calibrations WHERE subject_id = ? ORDER BY id");
  c.Bind(1, lab_subject);
  Statement put = archive.Prepare(
      "INSERT INTO calibrations (subject_id, subject, model, model_version, protocol, created, origin) "
      "VALUES (?, ?, ?, ?, ?, ?, ?) ON CONFLICT (origin) DO NOTHING");
  while (c.Step()) {
    CopyRow(c, "ibtttt", put);  // parameter 1, the lab's id, is replaced by the archive's subject
    put.Bind(1, id).Bind(7, origin + "/c" + std::to_string(c.Int(0)));
    put.Step();
    put.Reset();
  }
  return id;
}

// The rows of `table` (columns of `kinds`) that belong to lab trial `trial`, as archive trial
// `target`'s.
void PushChildRows(Database& lab, Database& archive, const std::string& table, const std::string& columns,
                   std::string_view kinds, int64_t trial, int64_t target) {
  Statement read = lab.Prepare("SELECT " + columns + " FROM " + table + " WHERE trial_id = ? ORDER BY id");
  read.Bind(1, trial);
  std::string params;
  for (size_t i = 0; i <= kinds.size(); ++i) params += i ? ", ?" : "?";
  Statement put = archive.Prepare("INSERT INTO " + table + " (" + columns + ", trial_id) VALUES (" + params + ")");
  const int last = static_cast<int>(kinds.size()) + 1;
  while (read.Step()) {
    CopyRow(read, kinds, put);
    put.Bind(last, target).Step();
    put.Reset();
  }
}

constexpr int kFrameRows = 100;  // rows per INSERT

void PushFrames(Database& lab, Database& archive, const char* table, int64_t trial, int64_t target,
                const std::atomic<bool>* abandon) {
  std::string many = std::string("INSERT INTO ") + table + " (trial_id, number, time, data) VALUES ";
  for (int r = 0; r < kFrameRows; ++r) many += r ? ", (?, ?, ?, ?)" : "(?, ?, ?, ?)";
  Statement batch = archive.Prepare(many);
  Statement single = archive.Prepare(std::string("INSERT INTO ") + table + " (trial_id, number, time, data) VALUES (?, ?, ?, ?)");
  Statement read = lab.Prepare(std::string("SELECT number, time, data FROM ") + table +
                               " WHERE trial_id = ? AND number > ? ORDER BY number LIMIT 1000");
  struct Row {
    int64_t number;
    double time;
    std::string data;
  };
  std::vector<Row> rows;
  int64_t after = -1;
  while (true) {
    if (abandon && *abandon) throw DatabaseError("archive: the push was abandoned (the server is stopping)");
    rows.clear();
    read.Bind(1, trial).Bind(2, after);
    while (read.Step()) rows.push_back({read.Int(0), read.Double(1), read.Blob(2)});
    read.Reset();
    if (rows.empty()) return;
    after = rows.back().number;
    size_t i = 0;
    for (; i + kFrameRows <= rows.size(); i += kFrameRows) {
      for (int r = 0; r < kFrameRows; ++r) {
        const Row& x = rows[i + r];
        batch.Bind(4 * r + 1, target).Bind(4 * r + 2, x.number).Bind(4 * r + 3, x.time)
            .BindBlob(4 * r + 4, x.data.data(), x.data.size());
      }
      batch.Step();
      batch.Reset();
    }
    for (; i < rows.size(); ++i) {
      single.Bind(1, target).Bind(2, rows[i].number).Bind(3, rows[i].time)
          .BindBlob(4, rows[i].data.data(), rows[i].data.size());
      single.Step();
      single.Reset();
    }
  }
}

}  // namespace

std::string StoreOrigin(Database& db) {
  Statement s = db.Prepare("SELECT value FROM meta WHERE key = 'origin'");
  if (!s.Step()) throw DatabaseError(db.redacted() + ": the store has no origin (meta)");
  return s.Text(0);
}

std::vector<int64_t> PendingPushes(Database& lab) {
  std::vector<int64_t> out;
  Statement s = lab.Prepare(
      "SELECT id FROM trials WHERE state = 'done' AND id NOT IN (SELECT trial_id FROM archive_pushes) ORDER BY id");
  while (s.Step()) out.push_back(s.Int(0));
  return out;
}

int64_t PushTrial(Database& lab, Database& archive, int64_t trial, const std::atomic<bool>* abandon) {
  const std::string lab_origin = StoreOrigin(lab);
  const std::string origin = lab_origin + "/t" + std::to_string(trial);
  Statement t = lab.Prepare(
      "SELECT trials.name, trials.started, trials.ended, trials.camera_rate, trials.filter, trials.settings, "
      "trials.model_hash, trials.frames, trials.created, trials.state, trials.source_trial, "
      "sessions.id, sessions.subject_id, sessions.operator, sessions.notes, sessions.created "
      "FROM trials JOIN sessions ON sessions.id = trials.session_id WHERE trials.id = ?");
  t.Bind(1, trial);
  if (!t.Step()) throw DatabaseError("archive: the lab has no trial " + std::to_string(trial));
  if (t.Text(9) != "done") throw DatabaseError("archive: trial " + std::to_string(trial) + " is not complete");
  int64_t target = 0;
  archive.Transaction([&] {
    if (const auto there = IdByOrigin(archive, "trials", origin)) {  // pushed before: only note it
      target = *there;
      return;
    }
    const int64_t subject = t.IsNull(12) ? 0 : PushSubject(lab, archive, t.Int(12), lab_origin);
    const std::string session_origin = lab_origin + "/s" + std::to_string(t.Int(11));
    Statement ses = archive.Prepare(
        "INSERT INTO sessions (subject_id, operator, notes, created, origin) VALUES (?, ?, ?, ?, ?) "
        "ON CONFLICT (origin) DO NOTHING");
    if (subject) ses.Bind(1, subject); else ses.BindNull(1);
    ses.Bind(2, t.Text(13)).Bind(3, t.Text(14)).Bind(4, t.Text(15)).Bind(5, session_origin).Step();
    const int64_t session = *IdByOrigin(archive, "sessions", session_origin);
    Statement add = archive.Prepare(
        "INSERT INTO trials (name, started, ended, camera_rate, filter, settings, model_hash, frames, created, state, "
        "session_id, source_trial, origin) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    CopyRow(t, "tdddtttitt", add);
    add.Bind(11, session);
    if (t.IsNull(10)) {
      add.BindNull(12);
    } else {
      const auto source = IdByOrigin(archive, "trials", lab_origin + "/t" + std::to_string(t.Int(10)));
      if (!source) throw DatabaseError("archive: trial " + std::to_string(trial) + " is reprocessed from trial " +
                                       std::to_string(t.Int(10)) + ", which is not in the archive yet");
      add.Bind(12, *source);
    }
    add.Bind(13, origin).Step();
    target = *IdByOrigin(archive, "trials", origin);
    PushChildRows(lab, archive, "events", "time, kind, message, created", "dttt", trial, target);
    PushChildRows(lab, archive, "annotations", "time, text, author", "dtt", trial, target);
    PushFrames(lab, archive, "raw_frames", trial, target, abandon);
    PushFrames(lab, archive, "result_frames", trial, target, abandon);
  });
  Statement note = lab.Prepare(
      "INSERT INTO archive_pushes (trial_id, archive_trial) VALUES (?, ?) ON CONFLICT (trial_id) DO NOTHING");
  note.Bind(1, trial).Bind(2, target).Step();
  return target;
}

Archiver::Archiver(std::string lab, std::string archive, ArchiverOptions o)
    : lab_(std::move(lab)), archive_(std::move(archive)), o_(std::move(o)) {
  status_.set_archive(Database::Redact(archive_));
  thread_ = std::thread([this] { Loop(); });
}

Archiver::~Archiver() {
  stop_ = true;
  cv_.notify_all();
  thread_.join();
}

v1::ArchiveStatus Archiver::status() const {
  std::lock_guard<std::mutex> lock(mu_);
  return status_;
}

void Archiver::Log(const std::string& line) const {
  if (o_.log) o_.log(line);
  else std::cerr << line << "\n";
}

void Archiver::Loop() {
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), o_.nice) != 0) {
  }  // not allowed: the push still runs, at the normal priority
  std::unique_ptr<Database> lab, archive;
  double retry_s = 1;
  std::string last_logged;
  auto wait = [&](double s) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait_for(lock, std::chrono::duration<double>(s), [&] { return stop_.load(); });
  };
  while (!stop_) {
    try {
      if (!lab) lab = std::make_unique<Database>(lab_);
      std::vector<int64_t> pending = PendingPushes(*lab);
      {
        std::lock_guard<std::mutex> lock(mu_);
        status_.set_pending(pending.size());
      }
      if (!archive) {
        archive = std::make_unique<Database>(archive_);
        std::lock_guard<std::mutex> lock(mu_);
        status_.set_connected(true);
      }
      for (size_t i = 0; i < pending.size() && !stop_; ++i) {
        const int64_t trial = pending[i];
        {
          std::lock_guard<std::mutex> lock(mu_);
          status_.set_pushing_trial(trial);
        }
        Log("archive: pushing trial " + std::to_string(trial) + " to " + status_.archive());
        const auto t0 = std::chrono::steady_clock::now();
        const int64_t there = PushTrial(*lab, *archive, trial, &stop_);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        char took[32];
        std::snprintf(took, sizeof took, "%.2f", s);
        Log("archive: trial " + std::to_string(trial) + " is archive trial " + std::to_string(there) + " (" + took + " s)");
        std::lock_guard<std::mutex> lock(mu_);
        status_.set_pushed(status_.pushed() + 1);
        status_.set_pending(pending.size() - i - 1);
        status_.set_pushing_trial(0);
        status_.clear_last_error();
      }
      retry_s = 1;
      last_logged.clear();
      wait(o_.poll_s);
    } catch (const std::exception& e) {
      if (stop_) break;
      const std::string what = e.what();
      {
        std::lock_guard<std::mutex> lock(mu_);
        status_.set_last_error(what);
        status_.set_pushing_trial(0);
        status_.set_connected(false);
      }
      if (what != last_logged) Log("archive: " + what + " — retrying");
      last_logged = what;
      archive.reset();  // reconnect: the connection may be gone
      wait(retry_s);
      retry_s = std::min(2 * retry_s, o_.retry_max_s);
    }
  }
}

}  // namespace myolive::storage
