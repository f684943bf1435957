#include "server/api/routes.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "server/pipeline/frame_loop.h"
#include "storage/export.h"
#include "storage/trials.h"

namespace myolive::api {

namespace {

// What a handler sees of its request.
struct Call {
  SharedState& st;
  const Request& req;
  const std::string& path;
  const Query& query;
  const storage::User& user;
  const std::string& address;
  storage::Database* db;  // the worker's connection; null without a database
  int64_t id = 0;         // the {id} of the route's pattern
};

enum class Access { kUser, kOperator };
struct Route {
  http::verb verb;
  const char* pattern;  // "/api/v1/trials/{id}/frames": {id} is a positive integer
  Access access;
  const char* forbidden;  // for a reviewer: "<forbidden> the operator role; …"
  // Without a database: this status and detail (0: the route works without one).
  int no_db_status;
  Reply (*handle)(Call&);
};

Reply Whole(Response r) { return Reply{std::move(r), nullptr}; }
Reply Fail(const Call& c, http::status s, const std::string& detail) { return Whole(Problem(c.req, s, detail)); }
Reply JsonOk(const Call& c, const google::protobuf::Message& m) { return Whole(Ok(c.req, "application/json", Json(m))); }
Reply JsonOk(const Call& c, std::string body) { return Whole(Ok(c.req, "application/json", std::move(body))); }

// ---- Session -------------------------------------------------------------------------------

Reply Logout(Call& c) {
  auto res = Ok(c.req, "application/json", "{}");
  if (c.db) {
    storage::RevokeToken(*c.db, CookieToken(c.req));
    storage::Audit(*c.db, c.user.name, "logout");
  }
  res.set(http::field::set_cookie, SessionCookie("", 0, c.st.tls != nullptr));
  return Whole(std::move(res));
}

Reply Session(Call& c) {
  v1::SessionInfo info;
  info.set_name(c.user.name);
  info.set_role(storage::ToString(c.user.role));
  info.set_demo(c.db == nullptr);
  return JsonOk(c, info);
}

// ---- Live ----------------------------------------------------------------------------------

Reply Status(Call& c) { return JsonOk(c, c.st.Status()); }

Reply NoLiveStream(Call& c) {
  return Fail(c, http::status::not_found, "a review server has no live stream: it serves the archive's trials");
}

Reply ModelOf(Call& c) {
  if (!c.st.runtime) return JsonOk(c, pipeline::MakeDrawing(c.st.model()));
  v1::ServerMessage m;
  m.ParseFromString(*c.st.runtime->hello());
  return JsonOk(c, m.hello().model());
}

// The latest frame, with the names of the clinical variables the frames carry (the Hello's:
// named also while no frame is tracked, for the review page).
Reply LiveFrame(Call& c) {
  if (!c.st.runtime) {  // a review server: no frame, only the names
    v1::Frame f;
    if (pipeline::HasClinicalSegments(c.st.model())) *f.mutable_clinical_variables() = pipeline::ClinicalVariablesMessage();
    return JsonOk(c, f);
  }
  v1::Frame f = c.st.runtime->latest_frame();
  v1::ServerMessage hello;
  hello.ParseFromString(*c.st.runtime->hello());
  *f.mutable_clinical_variables() = hello.hello().clinical();
  return JsonOk(c, f);
}

Reply LiveCommand(Call& c) {
  if (!c.st.runtime) return NoLiveStream(c);
  v1::Command cmd;
  if (!google::protobuf::util::JsonStringToMessage(c.req.body(), &cmd).ok())
    return Fail(c, http::status::bad_request, "expected the JSON of myolive.v1.Command, e.g. {\"reinitialize\":{}}");
  const LiveService::Answer a = c.st.live.Command(cmd, c.user, c.db);
  if (a.status == 200) return JsonOk(c, a.body);
  return Fail(c, static_cast<http::status>(a.status), a.body);
}

// ---- Subjects, sessions, trials ------------------------------------------------------------

Reply Subjects(Call& c) { return JsonOk(c, storage::ListSubjects(*c.db, c.query.Get("code"))); }
Reply Sessions(Call& c) { return JsonOk(c, storage::ListSessions(*c.db, c.query.Get("subject"))); }

Reply AddSubject(Call& c) {
  v1::SubjectRecord r;
  if (!google::protobuf::util::JsonStringToMessage(c.req.body(), &r).ok())
    return Fail(c, http::status::bad_request, "expected {\"code\": …, \"mass\": kg, \"height\": m, \"notes\": …}");
  if (!(r.mass() >= 0 && r.mass() < 500) || !(r.height() >= 0 && r.height() < 3))
    return Fail(c, http::status::bad_request, "implausible mass or height");
  try {
    const v1::SubjectRecord created = storage::AddSubject(*c.db, r);
    storage::Audit(*c.db, c.user.name, "subject_added", created.code());
    return JsonOk(c, created);
  } catch (const storage::DatabaseError& e) {
    return Fail(c, http::status::conflict, e.what());
  }
}

Reply Trials(Call& c) {
  storage::TrialFilter f;
  f.session_id = c.query.Int("session", 0);
  f.name = c.query.Get("name");
  f.subject_code = c.query.Get("subject");
  f.limit = static_cast<int>(std::clamp<long long>(c.query.Int("limit", 1000), 0, 100000));
  return JsonOk(c, storage::ListTrials(*c.db, f));
}

Reply Trial(Call& c) {
  const auto t = storage::GetTrial(*c.db, c.id);
  if (!t) return Fail(c, http::status::not_found, "no trial " + std::to_string(c.id));
  return JsonOk(c, *t);
}

void Varint(uint64_t v, std::string* out) {
  for (; v >= 0x80; v >>= 7) out->push_back(static_cast<char>(v | 0x80));
  out->push_back(static_cast<char>(v));
}

// A trial's result frames with their measured points and the geometry recomputed from the
// coordinates (the model scaled with the trial's factors), a page of frames per chunk:
// {"trialId": …, "frames": [...]} in JSON, or the bytes of a myolive.v1.FrameList.
class TrialFrames : public ChunkSource {
 public:
  TrialFrames(const biomech::Model& reference, const v1::TrialRecord& trial, double from, double to,
              long long limit, bool protobuf)
      : model_(ScaledFor(reference, trial)), kin_(model_), mus_(model_), id_(trial.id()),
        raw_id_(trial.source_trial() ? trial.source_trial() : trial.id()), from_(from), to_(to), left_(limit),
        protobuf_(protobuf) {}

  bool Next(storage::Database* db, std::string* out) override {
    if (!started_) {
      started_ = true;
      if (protobuf_) {
        if (id_ != 0) out->push_back(0x08), Varint(static_cast<uint64_t>(id_), out);  // trial_id = 1
      } else {
        *out += "{\"trialId\":\"" + std::to_string(id_) + "\",\"frames\":[";
      }
    }
    constexpr long long kPage = 100;
    const int n = static_cast<int>(std::min(kPage, left_));
    std::vector<v1::Frame> frames = storage::ReadResultFrames(*db, id_, from_, to_, n, after_);
    std::vector<v1::RawFrame> raw;
    if (!frames.empty())
      raw = storage::ReadRawFrames(*db, raw_id_, -1e300, 1e300,
                                   static_cast<int>(frames.back().number() - frames.front().number() + 1),
                                   static_cast<int64_t>(frames.front().number()) - 1);
    size_t r = 0;
    for (v1::Frame& f : frames) {
      // The measured points from the raw frame (the finite ones, as the live frame has them).
      while (r < raw.size() && raw[r].number() < f.number()) ++r;
      if (r < raw.size() && raw[r].number() == f.number())
        for (int c = 0; c + 2 < raw[r].points_size(); c += 3)
          if (std::isfinite(raw[r].points(c)) && std::isfinite(raw[r].points(c + 1)) && std::isfinite(raw[r].points(c + 2)))
            for (int i = 0; i < 3; ++i) f.add_points(raw[r].points(c + i));
      if (f.coordinates_size() == model_.num_dofs) {
        Eigen::VectorXd z(model_.num_dofs);
        for (int j = 0; j < z.size(); ++j) z[j] = f.coordinates(j);
        pipeline::FillGeometry(model_, z, &kin_, &mus_, &f);
      }
      if (protobuf_) {
        out->push_back(0x12);  // frames = 2, length-delimited
        Varint(f.ByteSizeLong(), out);
        f.AppendToString(out);
      } else {
        if (sent_ > 0) out->push_back(',');
        *out += Json(f);
      }
      ++sent_;
    }
    left_ -= static_cast<long long>(frames.size());
    if (!frames.empty()) after_ = static_cast<int64_t>(frames.back().number());
    const bool more = static_cast<long long>(frames.size()) == n && left_ > 0;
    if (!more && !protobuf_) *out += "]}";
    return more;
  }

 private:
  static biomech::Model ScaledFor(const biomech::Model& reference, const v1::TrialRecord& trial) {
    biomech::Model model = reference;
    v1::TrialSettings settings;
    (void)google::protobuf::util::JsonStringToMessage(trial.settings(), &settings);
    if (settings.scale_factors_size() == model.num_scale_factors) {
      Eigen::VectorXd k(model.num_scale_factors);
      for (int i = 0; i < k.size(); ++i) k[i] = settings.scale_factors(i);
      biomech::ApplyScaleFactors(k, &model);
    }
    return model;
  }
  biomech::Model model_;
  biomech::KinematicsWorkspace kin_;
  biomech::MuscleWorkspace mus_;
  const int64_t id_, raw_id_;
  const double from_, to_;
  long long left_;
  const bool protobuf_;
  bool started_ = false;
  int64_t after_ = -1;
  long long sent_ = 0;
};

Reply Frames(Call& c) {
  const auto t = storage::GetTrial(*c.db, c.id);
  if (!t) return Fail(c, http::status::not_found, "no trial " + std::to_string(c.id));
  const long long limit = c.query.Int("limit", 6000);
  if (limit < 0 || limit > kMaxFramesPerRequest)
    return Fail(c, http::status::bad_request,
                "limit takes 0 to " + std::to_string(kMaxFramesPerRequest) + " frames; ask for later frames with from");
  const bool protobuf = c.query.Get("format") == "protobuf";
  Response head = Ok(c.req, protobuf ? "application/x-protobuf" : "application/json", "");
  return Reply{std::move(head), std::make_shared<TrialFrames>(c.st.model(), *t, c.query.Double("from", -1e300),
                                                              c.query.Double("to", 1e300), limit, protobuf)};
}

Reply Export(Call& c) {
  const auto t = storage::GetTrial(*c.db, c.id);
  if (!t) return Fail(c, http::status::not_found, "no trial " + std::to_string(c.id));
  storage::ExportOptions eo;
  eo.what = storage::ParseExportWhat(c.query.Get("what").empty() ? "kinematics" : c.query.Get("what"));
  eo.format = storage::ParseExportFormat(c.query.Get("format").empty() ? "sto" : c.query.Get("format"));
  eo.per_kg = c.query.Flag("per_kg");
  eo.from = c.query.Double("from", -1e300), eo.to = c.query.Double("to", 1e300);
  eo.max_frames = kMaxExportFrames;
  std::string body;
  try {
    body = storage::ExportTrial(*c.db, c.id, ExportNamesOf(c.st.model()), eo);
  } catch (const std::length_error& e) {
    return Fail(c, http::status::payload_too_large, e.what());
  }
  const std::string file = storage::ExportFileName(c.id, eo);
  storage::Audit(*c.db, c.user.name, "export", file);
  const char* type = eo.format == storage::ExportFormat::kCsv   ? "text/csv; charset=utf-8"
                     : eo.format == storage::ExportFormat::kC3d ? "application/octet-stream"
                                                                 : "text/plain; charset=utf-8";
  auto res = Ok(c.req, type, std::move(body));
  res.set(http::field::content_disposition, "attachment; filename=\"" + file + "\"");
  return Whole(std::move(res));
}

Reply Reprocess(Call& c) {
  v1::ReprocessRequest rq;
  if (!c.req.body().empty() && !google::protobuf::util::JsonStringToMessage(c.req.body(), &rq).ok())
    return Fail(c, http::status::bad_request,
                "expected {\"filter\": \"ekf-k\"|\"reference\"|\"ekf-d\", \"sigmaW2\": …, \"subjectMass\": …}");
  ReprocessOptions ro;
  if (!rq.filter().empty()) ro.filter = rq.filter();
  ro.sigma_w2 = rq.sigma_w2(), ro.subject_mass = rq.subject_mass();
  try {
    const int64_t created = c.st.reprocessor->Start(c.id, ro, c.user.name);
    return JsonOk(c, "{\"trialId\":\"" + std::to_string(created) + "\"}");
  } catch (const std::invalid_argument& e) {
    return Fail(c, http::status::bad_request, e.what());
  } catch (const std::runtime_error& e) {
    return Fail(c, http::status::conflict, e.what());
  }
}

Reply DeleteTrial(Call& c) {
  const std::string id = std::to_string(c.id);
  if (c.st.options.recorder && c.st.options.recorder->stats().trial_id == c.id)
    return Fail(c, http::status::conflict, "trial " + id + " is being recorded: stop the recording first");
  const auto t = storage::GetTrial(*c.db, c.id);
  if (!t || !storage::DeleteTrial(*c.db, c.id)) return Fail(c, http::status::not_found, "no trial " + id);
  storage::Audit(*c.db, c.user.name, "trial_deleted", id + " " + t->name());
  return JsonOk(c, "{\"deleted\":\"" + id + "\"}");
}

constexpr const char* kNoStore = "this server stores nothing: start it with --db";
const Route kRoutes[] = {
    {http::verb::post, "/api/v1/logout", Access::kUser, "", 0, Logout},
    {http::verb::get, "/api/v1/session", Access::kUser, "", 0, Session},
    {http::verb::get, "/api/v1/status", Access::kUser, "", 0, Status},
    {http::verb::get, "/api/v1/model", Access::kUser, "", 0, ModelOf},
    {http::verb::get, "/api/v1/live/frame", Access::kUser, "", 0, LiveFrame},
    {http::verb::post, "/api/v1/live/commands", Access::kOperator, "commands need", 0, LiveCommand},
    {http::verb::get, "/api/v1/subjects", Access::kUser, "", 404, Subjects},
    {http::verb::post, "/api/v1/subjects", Access::kOperator, "creating subjects needs", 409, AddSubject},
    {http::verb::get, "/api/v1/sessions", Access::kUser, "", 404, Sessions},
    {http::verb::get, "/api/v1/trials", Access::kUser, "", 404, Trials},
    {http::verb::get, "/api/v1/trials/{id}", Access::kUser, "", 404, Trial},
    {http::verb::delete_, "/api/v1/trials/{id}", Access::kOperator, "deleting trials needs", 409, DeleteTrial},
    {http::verb::get, "/api/v1/trials/{id}/frames", Access::kUser, "", 404, Frames},
    {http::verb::get, "/api/v1/trials/{id}/export", Access::kUser, "", 404, Export},
    {http::verb::post, "/api/v1/trials/{id}/reprocess", Access::kOperator, "reprocessing needs", 409, Reprocess},
};

// POST /api/v1/login {"name": …, "password": …}: a session cookie and the caller's role. Failed
// logins back off per account and address (429 with Retry-After); every attempt is audited.
Reply Login(SharedState& st, const Request& req, const std::string& address, storage::Database* db) {
  v1::LoginRequest login;
  if (!google::protobuf::util::JsonStringToMessage(req.body(), &login).ok())
    return Whole(Problem(req, http::status::bad_request, "expected {\"name\": …, \"password\": …}"));
  v1::SessionInfo info;
  if (!db) {  // demo: nothing to log in to
    info.set_name("demo"), info.set_role("operator"), info.set_demo(true);
    return Whole(Ok(req, "application/json", Json(info)));
  }
  const char* why = "";
  const auto wait = st.logins.Admit(login.name(), address, &why);
  if (wait > Clock::duration::zero()) {
    storage::Audit(*db, login.name(), "login_throttled", address + ": " + why);
    const long seconds = static_cast<long>(std::ceil(std::chrono::duration<double>(wait).count()));
    auto res = Problem(req, http::status::too_many_requests,
                       std::string(why) + ": try again in " + std::to_string(seconds) + " s");
    res.set(http::field::retry_after, std::to_string(seconds));
    return Whole(std::move(res));
  }
  const auto user = storage::CheckPassword(*db, login.name(), login.password());
  if (!user) {
    st.logins.Failed(login.name(), address);
    storage::Audit(*db, login.name(), "login_failed", address);
    return Whole(Problem(req, http::status::unauthorized, "wrong name or password"));
  }
  st.logins.Succeeded(login.name());
  const double ttl = 3600 * st.options.session_hours;
  const std::string token = storage::IssueToken(*db, *user, storage::TokenKind::kSession, ttl);
  storage::Audit(*db, user->name, "login", address);
  info.set_name(user->name), info.set_role(storage::ToString(user->role));
  auto res = Ok(req, "application/json", Json(info));
  res.set(http::field::set_cookie, SessionCookie(token, ttl, st.tls != nullptr));
  return Whole(std::move(res));
}

}  // namespace

Reply Answer(SharedState& st, const Request& req, const std::string& address, storage::Database* db) {
  const std::string target(req.target());
  if (target.empty() || target[0] != '/' || target.find("..") != std::string::npos ||
      target.find('\\') != std::string::npos)
    return Whole(Problem(req, http::status::bad_request, "bad request target"));
  const std::string path = target.substr(0, target.find('?'));
  if (req.method() == http::verb::get && path.rfind("/api/", 0) != 0) {
    if (auto file = StaticFile(req, st.options.web_root, path)) return Whole(std::move(*file));
    if (path == "/" || path == "/index.html") return Whole(Ok(req, "text/html; charset=utf-8", kIndexPage));
    return Whole(Problem(req, http::status::not_found, "no resource " + path));
  }
  if (req.method() == http::verb::post && path == "/api/v1/login") return Login(st, req, address, db);
  const std::optional<storage::User> user = Authenticate(req, db);
  if (!user)
    return Whole(Problem(req, http::status::unauthorized, "log in first (POST /api/v1/login) or send an API token"));
  const Query query(target);
  bool path_known = false;
  for (const Route& r : kRoutes) {
    int64_t id = 0;
    if (!MatchPath(r.pattern, path, &id)) continue;
    path_known = true;
    if (r.verb != req.method()) continue;
    if (r.access == Access::kOperator && !MayCommand(*user))
      return Whole(Problem(req, http::status::forbidden,
                           std::string(r.forbidden) + " the operator role; " + user->name + " is a " +
                               storage::ToString(user->role)));
    if (r.no_db_status && !db) return Whole(Problem(req, static_cast<http::status>(r.no_db_status), kNoStore));
    Call call{st, req, path, query, *user, address, db, id};
    try {
      return r.handle(call);
    } catch (const std::invalid_argument& e) {  // a bad parameter
      return Whole(Problem(req, http::status::bad_request, e.what()));
    } catch (const storage::DatabaseError& e) {
      return Whole(Problem(req, http::status::service_unavailable, e.what()));
    }
  }
  if (path_known || req.method() != http::verb::get)
    return Whole(Problem(req, http::status::method_not_allowed, "method not allowed"));
  return Whole(Problem(req, http::status::not_found, "no resource " + path));
}

std::optional<storage::User> AdmitUpgrade(const Request& req, storage::Database* db,
                                          Response* refusal) {
  if (req.target() != "/ws/live") {
    *refusal = Problem(req, http::status::not_found, "no WebSocket at this path");
    return std::nullopt;
  }
  if (!SameOrigin(req)) {
    *refusal = Problem(req, http::status::forbidden, "WebSocket from another origin");
    return std::nullopt;
  }
  auto user = Authenticate(req, db);
  if (!user) *refusal = Problem(req, http::status::unauthorized, "log in first (POST /api/v1/login)");
  return user;
}

}  // namespace myolive::api
