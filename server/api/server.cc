#include "server/api/server.h"

#include <google/protobuf/util/json_util.h>

#include "myolive/v1/server.pb.h"
#include "server/api/reprocess.h"
#include "server/pipeline/calibration.h"
#include "storage/export.h"
#include "storage/trials.h"

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <mutex>
#include <set>
#include <thread>

namespace myolive::api {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

// A live WebSocket client, over TCP or TLS: what the fan-out needs of it.
class LiveClient {
 public:
  virtual ~LiveClient() = default;
  virtual void Send(std::shared_ptr<const std::string> msg, Clock::time_point arrival = {}) = 0;
};

using TlsStream = beast::ssl_stream<beast::tcp_stream>;

struct Server::State {
  pipeline::Runtime* runtime;
  ServerOptions options;
  net::io_context ioc;
  std::vector<std::thread> threads;
  std::unique_ptr<tcp::acceptor> acceptor;
  std::mutex mu;
  std::set<LiveClient*> sessions;
  std::unique_ptr<net::ssl::context> tls;  // set: every connection is TLS
  std::atomic<uint64_t> dropped{0};
  // Frame arrival → its bytes handed to the kernel, µs, the last 8192 writes of any client.
  std::mutex latency_mu;
  std::vector<float> latency_us = std::vector<float>(8192, 0.f);
  size_t latency_count = 0;
  void AddLatency(float us) {
    std::lock_guard<std::mutex> lock(latency_mu);
    latency_us[latency_count++ % latency_us.size()] = us;
  }

  // A command from a user allowed to command (REST or WebSocket): an HTTP status and the JSON
  // answer (or the problem's detail).
  std::pair<int, std::string> Command(const v1::Command& c, const storage::User& user);
  void Event(const std::string& kind, const std::string& message);
  // Calibrations the tracker made for the chosen subject go to the database (io thread, 4 Hz).
  void StoreNewCalibrations();
  std::unique_ptr<net::steady_timer> calibration_timer;
  uint64_t stored_generation = 0;
  std::atomic<uint32_t> calibrations_stored{0};
  std::string chosen_subject;  // under mu: for the trials recorded
  std::unique_ptr<Reprocessor> reprocessor;  // with a database
};
void CalibrationTimer(std::shared_ptr<Server::State> state);

namespace {

std::string Json(const google::protobuf::Message& m) {
  google::protobuf::util::JsonPrintOptions o;
  o.always_print_primitive_fields = true;
  std::string s;
  (void)google::protobuf::util::MessageToJsonString(m, &s, o);
  return s;
}

std::string JsonString(const std::string& v) {
  std::string o = "\"";
  for (unsigned char c : v) {
    if (c == '"' || c == '\\') o += '\\', o += static_cast<char>(c);
    else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else o += static_cast<char>(c);
  }
  return o + "\"";
}

http::response<http::string_body> Problem(const http::request<http::string_body>& req,
                                          http::status status, const std::string& detail) {
  http::response<http::string_body> res{status, req.version()};
  res.set(http::field::content_type, "application/problem+json");
  res.keep_alive(req.keep_alive());
  res.body() = "{\"title\":" + JsonString(std::string(http::obsolete_reason(status))) + ",\"status\":" +
               std::to_string(static_cast<int>(status)) + ",\"detail\":" + JsonString(detail) + "}";
  res.prepare_payload();
  return res;
}

http::response<http::string_body> Ok(const http::request<http::string_body>& req,
                                     const std::string& type, std::string body) {
  http::response<http::string_body> res{http::status::ok, req.version()};
  res.set(http::field::content_type, type);
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

constexpr const char* kIndex = R"(<!doctype html><html><head><meta charset="utf-8">
<title>myolive</title></head><body><h1>myolive</h1>
<p>Live frames: WebSocket <code>/ws/live</code> (binary <code>myolive.v1.ServerMessage</code>).
REST: <a href="/api/v1/status">/api/v1/status</a>, <a href="/api/v1/model">/api/v1/model</a>,
<a href="/api/v1/live/frame">/api/v1/live/frame</a>.</p>
<pre id="s"></pre><script>
setInterval(()=>fetch('/api/v1/status').then(r=>r.json()).then(j=>{
document.getElementById('s').textContent=JSON.stringify(j,null,1)}),1000);</script>
</body></html>)";

std::string ContentType(const std::filesystem::path& p) {
  static const std::pair<const char*, const char*> kTypes[] = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},   {".json", "application/json"},
      {".svg", "image/svg+xml"},             {".png", "image/png"},
      {".wasm", "application/wasm"},         {".ico", "image/x-icon"},
      {".woff2", "font/woff2"},              {".map", "application/json"}};
  const std::string ext = p.extension().string();
  for (const auto& [e, t] : kTypes)
    if (ext == e) return t;
  return "application/octet-stream";
}

// A file of the web client, or nullopt. `path` is already free of ".." and backslashes.
std::optional<http::response<http::string_body>> StaticFile(const http::request<http::string_body>& req,
                                                            const std::string& root, const std::string& path) {
  if (root.empty()) return std::nullopt;
  namespace fs = std::filesystem;
  fs::path file = fs::path(root) / (path == "/" ? "index.html" : path.substr(1));
  std::error_code ec;
  // Client-side routes (/review/...) get the page; assets must exist.
  if (!fs::is_regular_file(file, ec) && path.rfind("/assets/", 0) != 0) file = fs::path(root) / "index.html";
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream body;
  body << in.rdbuf();
  http::response<http::string_body> res{http::status::ok, req.version()};
  res.set(http::field::content_type, ContentType(file));
  // Vite names assets by content hash: cache them for good, the page never.
  res.set(http::field::cache_control,
          path.rfind("/assets/", 0) == 0 ? "public, max-age=31536000, immutable" : "no-cache");
  res.set("X-Content-Type-Options", "nosniff");
  res.keep_alive(req.keep_alive());
  res.body() = body.str();
  res.prepare_payload();
  return res;
}

// Who is calling: from the session cookie or a bearer token; the demo operator without a
// database; nullopt when unauthenticated.
std::string CookieToken(const http::request<http::string_body>& req) {
  const auto cookie = req.find(http::field::cookie);
  if (cookie == req.end()) return {};
  const std::string c(cookie->value());
  const std::string key = "myolive_session=";
  for (size_t p = 0; (p = c.find(key, p)) != std::string::npos; p += key.size())
    if (p == 0 || c[p - 1] == ' ' || c[p - 1] == ';') {
      const size_t end = c.find(';', p);
      return c.substr(p + key.size(), (end == std::string::npos ? c.size() : end) - p - key.size());
    }
  return {};
}

std::optional<storage::User> Authenticate(const http::request<http::string_body>& req,
                                          storage::Database* db) {
  if (!db) return storage::User{0, "demo", storage::Role::kOperator};
  std::string token;
  const auto auth = req.find(http::field::authorization);
  if (auth != req.end() && auth->value().starts_with("Bearer ")) token = std::string(auth->value().substr(7));
  if (token.empty()) token = CookieToken(req);
  if (token.empty()) return std::nullopt;
  return storage::UserForToken(*db, token);
}

std::string SessionCookie(const std::string& token, double max_age_s, bool secure) {
  return "myolive_session=" + token + "; Path=/; HttpOnly; SameSite=Strict" + (secure ? "; Secure" : "") +
         "; Max-Age=" + std::to_string(static_cast<long>(max_age_s));
}

// A WebSocket upgrade must come from a page the server served: its Origin's host equals Host.
bool SameOrigin(const http::request<http::string_body>& req) {
  const auto origin = req.find(http::field::origin);
  if (origin == req.end()) return true;  // not a browser (scripts authenticate with a token)
  const std::string o(origin->value());
  const size_t scheme = o.find("://");
  return scheme != std::string::npos && o.substr(scheme + 3) == std::string(req[http::field::host]);
}

bool MayCommand(const storage::User& u) { return u.role != storage::Role::kReviewer; }



// The query string's parameters, percent-decoded; numbers are checked.
class Query {
 public:
  explicit Query(const std::string& target) {
    const size_t q = target.find('?');
    if (q == std::string::npos) return;
    std::string s = target.substr(q + 1);
    for (size_t p = 0; p <= s.size();) {
      const size_t amp = std::min(s.find('&', p), s.size());
      const std::string kv = s.substr(p, amp - p);
      const size_t eq = kv.find('=');
      if (!kv.empty()) params_.emplace_back(Decode(kv.substr(0, eq)), eq == std::string::npos ? "" : Decode(kv.substr(eq + 1)));
      p = amp + 1;
    }
  }
  std::string Get(const std::string& key) const {
    for (const auto& [k, v] : params_)
      if (k == key) return v;
    return "";
  }
  long long Int(const std::string& key, long long fallback) const {
    const std::string v = Get(key);
    if (v.empty()) return fallback;
    char* end = nullptr;
    const long long x = std::strtoll(v.c_str(), &end, 10);
    if (*end != '\0') throw std::invalid_argument("parameter " + key + " must be an integer, got '" + v + "'");
    return x;
  }
  double Double(const std::string& key, double fallback) const {
    const std::string v = Get(key);
    if (v.empty()) return fallback;
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (*end != '\0' || !std::isfinite(x)) throw std::invalid_argument("parameter " + key + " must be a number, got '" + v + "'");
    return x;
  }

 private:
  static std::string Decode(const std::string& s) {
    std::string o;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '+') o += ' ';
      else if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
               std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
        o += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
        i += 2;
      } else o += s[i];
    }
    return o;
  }
  std::vector<std::pair<std::string, std::string>> params_;
};

}  // namespace

template <class Stream>
class WebSocketSession : public LiveClient, public std::enable_shared_from_this<WebSocketSession<Stream>> {
 public:
  WebSocketSession(Stream&& stream, std::shared_ptr<Server::State> state, storage::User user)
      : ws_(std::move(stream)), state_(std::move(state)), watchdog_(ws_.get_executor()),
        user_(std::move(user)) {}
  ~WebSocketSession() {
    std::lock_guard<std::mutex> lock(state_->mu);
    state_->sessions.erase(this);
  }

  void Run(http::request<http::string_body> req) {
    beast::get_lowest_layer(ws_).expires_never();  // the WebSocket's own timeouts apply
    if (state_->options.socket_send_buffer > 0) {
      beast::error_code ec;
      beast::get_lowest_layer(ws_).socket().set_option(
          net::socket_base::send_buffer_size(state_->options.socket_send_buffer), ec);
    }
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(64 * 1024);
    ws_.binary(true);
    ws_.async_accept(req, beast::bind_front_handler(&WebSocketSession::OnAccept, this->shared_from_this()));
  }

  // Called from any thread: hands the message to this session's strand.
  void Send(std::shared_ptr<const std::string> msg, Clock::time_point arrival = {}) override {
    net::post(ws_.get_executor(), [self = this->shared_from_this(), msg = std::move(msg), arrival]() mutable {
      self->Enqueue(std::move(msg), arrival);
    });
  }

 private:
  void OnAccept(beast::error_code ec) {
    if (ec) return;
    {
      std::lock_guard<std::mutex> lock(state_->mu);
      state_->sessions.insert(this);
    }
    Enqueue(state_->runtime->hello());
    Read();
    Watch();
  }

  // Once a second: a write in flight for longer than the stall limit means the client stopped
  // reading (its TCP window is full); close it so that it holds no resources.
  void Watch() {
    watchdog_.expires_after(std::chrono::seconds(1));
    watchdog_.async_wait([self = this->shared_from_this()](beast::error_code ec) {
      if (ec) return;
      if (self->writing_ &&
          std::chrono::steady_clock::now() - self->write_started_ > self->state_->options.write_stall_limit) {
        beast::get_lowest_layer(self->ws_).close();
        return;
      }
      self->Watch();
    });
  }

  void Read() {
    ws_.async_read(buffer_, beast::bind_front_handler(&WebSocketSession::OnRead, this->shared_from_this()));
  }

  void OnRead(beast::error_code ec, size_t) {
    if (ec) {  // closed, timed out, or a message over read_message_max
      watchdog_.cancel();
      return;
    }
    v1::ClientMessage m;
    const bool ok = ws_.got_binary() &&
                    m.ParseFromArray(buffer_.data().data(), static_cast<int>(buffer_.size()));
    buffer_.consume(buffer_.size());
    if (!ok) {  // garbage or a text message: close cleanly, the server goes on
      ws_.async_close(websocket::close_reason(websocket::close_code::policy_error, "expected a binary myolive.v1.ClientMessage"),
                      [self = this->shared_from_this()](beast::error_code) {});
      return;
    }
    if (m.has_subscribe()) {
      const double hz = m.subscribe().max_rate_hz();
      min_interval_ = hz > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(0.999 / hz))
                             : Clock::duration::zero();
    }
    if (m.has_command()) {
      if (MayCommand(user_)) {
        const auto [code, answer] = state_->Command(m.command(), user_);
        if (code != 200) {
          v1::ServerMessage e;
          e.mutable_event()->set_kind("command_failed");
          e.mutable_event()->set_message(answer);
          Enqueue(std::make_shared<const std::string>(e.SerializeAsString()));
        }
      } else {
        v1::ServerMessage e;
        e.mutable_event()->set_kind("forbidden");
        e.mutable_event()->set_message("commands need the operator role; " + user_.name + " is a " +
                                       storage::ToString(user_.role));
        Enqueue(std::make_shared<const std::string>(e.SerializeAsString()));
      }
    }
    Read();
  }

  void Enqueue(std::shared_ptr<const std::string> msg, Clock::time_point arrival = {}) {
    // Frames under a Subscribe rate limit: only when due.
    if (arrival != Clock::time_point{} && min_interval_ > Clock::duration::zero()) {
      if (arrival - last_sent_ < min_interval_) return;
      last_sent_ = arrival;
    }
    // Keep the newest: drop the oldest waiting frame (never the one being written).
    if (queue_.size() >= state_->options.client_queue) {
      queue_.erase(queue_.begin() + (writing_ ? 1 : 0));
      ++state_->dropped;
    }
    queue_.push_back({std::move(msg), arrival});
    if (!writing_) Write();
  }

  void Write() {
    writing_ = true;
    write_started_ = Clock::now();
    ws_.async_write(net::buffer(*queue_.front().first),
                    beast::bind_front_handler(&WebSocketSession::OnWrite, this->shared_from_this()));
  }

  void OnWrite(beast::error_code ec, size_t) {
    writing_ = false;
    if (ec) {
      watchdog_.cancel();
      return;
    }
    if (queue_.front().second != Clock::time_point{})
      state_->AddLatency(std::chrono::duration<float, std::micro>(Clock::now() - queue_.front().second).count());
    queue_.pop_front();
    if (!queue_.empty()) Write();
  }

  websocket::stream<Stream> ws_;
  std::shared_ptr<Server::State> state_;
  beast::flat_buffer buffer_;
  std::deque<std::pair<std::shared_ptr<const std::string>, Clock::time_point>> queue_;
  Clock::duration min_interval_{};  // Subscribe{max_rate_hz}
  Clock::time_point last_sent_{};
  bool writing_ = false;
  std::chrono::steady_clock::time_point write_started_;
  net::steady_timer watchdog_;
  storage::User user_;
};

v1::Status StatusOf(Server::State& st) {
  v1::Status s = st.runtime->status();
  {
    std::lock_guard<std::mutex> lock(st.mu);
    s.set_clients(st.sessions.size());
  }
  s.set_client_frames_dropped(st.dropped);
  {
    std::vector<float> l;
    {
      std::lock_guard<std::mutex> lock(st.latency_mu);
      l.assign(st.latency_us.begin(), st.latency_us.begin() + std::min(st.latency_count, st.latency_us.size()));
    }
    if (!l.empty()) {
      std::sort(l.begin(), l.end());
      s.set_send_latency_median_us(l[l.size() / 2]);
      s.set_send_latency_p99_us(l[std::min(l.size() - 1, static_cast<size_t>(0.99 * l.size()))]);
    }
  }
  s.set_calibrations_stored(st.calibrations_stored);
  if (storage::Recorder* r = st.options.recorder) {
    const storage::RecorderStats rs = r->stats();
    s.set_recording(rs.trial_id != 0);
    s.set_trial_id(rs.trial_id);
    s.set_recorded_frames(rs.committed);
    s.set_recording_dropped(rs.dropped);
  }
  return s;
}

template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  static constexpr bool kTls = std::is_same_v<Stream, TlsStream>;
  HttpSession(Stream&& stream, std::shared_ptr<Server::State> state)
      : stream_(std::move(stream)), state_(std::move(state)) {}

  void Run() {
    if constexpr (kTls) {
      beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(30));
      stream_.async_handshake(net::ssl::stream_base::server, [self = this->shared_from_this()](beast::error_code ec) {
        if (!ec) self->Read();  // a failed handshake (plain HTTP, bad client) just closes
      });
    } else {
      Read();
    }
  }

 private:
  void Close() {
    beast::error_code ec;
    if constexpr (kTls) {
      beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(5));
      stream_.async_shutdown([self = this->shared_from_this()](beast::error_code) {});
    } else {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    }
  }

  void Read() {
    parser_.emplace();
    parser_->body_limit(64 * 1024);
    beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::OnRead, this->shared_from_this()));
  }

  void OnRead(beast::error_code ec, size_t) {
    if (ec == http::error::end_of_stream) return Close();
    if (ec) {  // malformed HTTP, too large, timeout: answer 400 when possible, then close
      if (ec != beast::error::timeout && beast::get_lowest_layer(stream_).socket().is_open()) {
        http::request<http::string_body> dummy;
        dummy.version(11);
        Send(Problem(dummy, http::status::bad_request, ec.message()), true);
      }
      return;
    }
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) {
      if (req.target() != "/ws/live") return Send(Problem(req, http::status::not_found, "no WebSocket at this path"), true);
      if (!SameOrigin(req))
        return Send(Problem(req, http::status::forbidden, "WebSocket from another origin"), true);
      auto user = Authenticate(req, state_->options.db);
      if (!user) return Send(Problem(req, http::status::unauthorized, "log in first (POST /api/v1/login)"), true);
      if constexpr (kTls)
        std::make_shared<WebSocketSession<TlsStream>>(std::move(stream_), state_, std::move(*user))->Run(std::move(req));
      else
        std::make_shared<WebSocketSession<beast::tcp_stream>>(beast::tcp_stream(stream_.release_socket()), state_,
                                                              std::move(*user))->Run(std::move(req));
      return;
    }
    Send(Handle(req), !req.keep_alive());
  }

  http::response<http::string_body> Handle(const http::request<http::string_body>& req) {
    const std::string target(req.target());
    if (target.empty() || target[0] != '/' || target.find("..") != std::string::npos ||
        target.find('\\') != std::string::npos)
      return Problem(req, http::status::bad_request, "bad request target");
    const std::string path = target.substr(0, target.find('?'));
    pipeline::Runtime& rt = *state_->runtime;
    storage::Database* db = state_->options.db;
    if (req.method() == http::verb::get && path.rfind("/api/", 0) != 0) {
      if (auto file = StaticFile(req, state_->options.web_root, path)) return std::move(*file);
      if (path == "/" || path == "/index.html") return Ok(req, "text/html; charset=utf-8", kIndex);
      return Problem(req, http::status::not_found, "no resource " + path);
    }
    if (req.method() == http::verb::post && path == "/api/v1/login") return Login(req);
    const std::optional<storage::User> user = Authenticate(req, db);
    if (!user) return Problem(req, http::status::unauthorized, "log in first (POST /api/v1/login) or send an API token");
    if (req.method() == http::verb::post && path == "/api/v1/logout") {
      auto res = Ok(req, "application/json", "{}");
      if (db) {
        storage::RevokeToken(*db, CookieToken(req));
        storage::Audit(*db, user->name, "logout");
      }
      res.set(http::field::set_cookie, SessionCookie("", 0, state_->tls != nullptr));
      return res;
    }
    if (req.method() == http::verb::get) {
      if (path == "/api/v1/session") {
        v1::SessionInfo info;
        info.set_name(user->name);
        info.set_role(storage::ToString(user->role));
        info.set_demo(db == nullptr);
        return Ok(req, "application/json", Json(info));
      }
      if (path == "/api/v1/status") {
        const v1::Status s = StatusOf(*state_);
        return Ok(req, "application/json", Json(s));
      }
      if (path == "/api/v1/model") {
        v1::ServerMessage m;
        m.ParseFromString(*rt.hello());
        return Ok(req, "application/json", Json(m.hello().model()));
      }
      if (path == "/api/v1/live/frame") return Ok(req, "application/json", Json(rt.latest_frame()));
      if (path.rfind("/api/v1/subjects", 0) == 0 || path.rfind("/api/v1/sessions", 0) == 0 ||
          path.rfind("/api/v1/trials", 0) == 0)
        return Review(req, path, target, *user);
      return Problem(req, http::status::not_found, "no resource " + path);
    }
    if (req.method() == http::verb::post && path == "/api/v1/subjects") {
      if (!MayCommand(*user)) return Problem(req, http::status::forbidden, "creating subjects needs the operator role");
      if (!db) return Problem(req, http::status::conflict, "this server stores no subjects: start it with --db");
      v1::SubjectRecord r;
      if (!google::protobuf::util::JsonStringToMessage(req.body(), &r).ok())
        return Problem(req, http::status::bad_request, "expected {\"code\": …, \"mass\": kg, \"height\": m, \"notes\": …}");
      if (!(r.mass() >= 0 && r.mass() < 500) || !(r.height() >= 0 && r.height() < 3))
        return Problem(req, http::status::bad_request, "implausible mass or height");
      try {
        const v1::SubjectRecord created = storage::AddSubject(*db, r);
        storage::Audit(*db, user->name, "subject_added", created.code());
        return Ok(req, "application/json", Json(created));
      } catch (const storage::DatabaseError& e) {
        return Problem(req, http::status::conflict, e.what());
      } catch (const std::invalid_argument& e) {
        return Problem(req, http::status::bad_request, e.what());
      }
    }
    if (req.method() == http::verb::post && path.rfind("/api/v1/trials/", 0) == 0 &&
        path.size() > 25 && path.compare(path.size() - 10, 10, "/reprocess") == 0) {
      if (!MayCommand(*user)) return Problem(req, http::status::forbidden, "reprocessing needs the operator role");
      if (!state_->reprocessor) return Problem(req, http::status::conflict, "this server stores nothing: start it with --db");
      const std::string id_text = path.substr(15, path.size() - 15 - 10);
      char* end = nullptr;
      const long long id = std::strtoll(id_text.c_str(), &end, 10);
      if (id_text.empty() || *end != '\0' || id <= 0) return Problem(req, http::status::not_found, "no resource " + path);
      v1::ReprocessRequest rq;
      if (!req.body().empty() && !google::protobuf::util::JsonStringToMessage(req.body(), &rq).ok())
        return Problem(req, http::status::bad_request, "expected {\"filter\": \"ekf-k\"|\"reference\"|\"ekf-d\", \"sigmaW2\": …, \"subjectMass\": …}");
      ReprocessOptions ro;
      if (!rq.filter().empty()) ro.filter = rq.filter();
      ro.sigma_w2 = rq.sigma_w2(), ro.subject_mass = rq.subject_mass();
      try {
        const int64_t created = state_->reprocessor->Start(id, ro, user->name);
        return Ok(req, "application/json", "{\"trialId\":\"" + std::to_string(created) + "\"}");
      } catch (const std::invalid_argument& e) {
        return Problem(req, http::status::bad_request, e.what());
      } catch (const std::runtime_error& e) {
        return Problem(req, http::status::conflict, e.what());
      }
    }
    if (req.method() == http::verb::delete_ && path.rfind("/api/v1/trials/", 0) == 0) {
      if (!MayCommand(*user)) return Problem(req, http::status::forbidden, "deleting trials needs the operator role");
      if (!db) return Problem(req, http::status::conflict, "this server stores nothing: start it with --db");
      const std::string id_text = path.substr(15);
      char* end = nullptr;
      const long long id = std::strtoll(id_text.c_str(), &end, 10);
      if (id_text.empty() || *end != '\0' || id <= 0) return Problem(req, http::status::not_found, "no resource " + path);
      if (state_->options.recorder && state_->options.recorder->stats().trial_id == id)
        return Problem(req, http::status::conflict, "trial " + id_text + " is being recorded: stop the recording first");
      const auto t = storage::GetTrial(*db, id);
      if (!t || !storage::DeleteTrial(*db, id)) return Problem(req, http::status::not_found, "no trial " + id_text);
      storage::Audit(*db, user->name, "trial_deleted", id_text + " " + t->name());
      return Ok(req, "application/json", "{\"deleted\":\"" + id_text + "\"}");
    }
    if (req.method() == http::verb::post && path == "/api/v1/live/commands") {
      if (!MayCommand(*user))
        return Problem(req, http::status::forbidden,
                       "commands need the operator role; " + user->name + " is a " + storage::ToString(user->role));
      v1::Command c;
      const auto st = google::protobuf::util::JsonStringToMessage(req.body(), &c);
      if (!st.ok())
        return Problem(req, http::status::bad_request,
                       "expected the JSON of myolive.v1.Command, e.g. {\"reinitialize\":{}}");
      const auto [code, answer] = state_->Command(c, *user);
      if (code == 200) return Ok(req, "application/json", answer);
      return Problem(req, static_cast<http::status>(code), answer);
    }
    return Problem(req, http::status::method_not_allowed, "method not allowed");
  }

  // Review: subjects, sessions, trials and a trial's frames (storage issue).
  http::response<http::string_body> Review(const http::request<http::string_body>& req,
                                           const std::string& path, const std::string& target,
                                           const storage::User& user) {
    storage::Database* db = state_->options.db;
    if (!db) return Problem(req, http::status::not_found, "this server stores nothing: start it with --db");
    const Query q(target);
    try {
      if (path == "/api/v1/subjects") return Ok(req, "application/json", Json(storage::ListSubjects(*db, q.Get("code"))));
      if (path == "/api/v1/sessions") return Ok(req, "application/json", Json(storage::ListSessions(*db, q.Get("subject"))));
      if (path == "/api/v1/trials") {
        storage::TrialFilter f;
        f.session_id = q.Int("session", 0);
        f.name = q.Get("name");
        f.subject_code = q.Get("subject");
        f.limit = static_cast<int>(q.Int("limit", 1000));
        return Ok(req, "application/json", Json(storage::ListTrials(*db, f)));
      }
      // /api/v1/trials/{id}[/frames]
      const std::string rest = path.substr(std::string("/api/v1/trials/").size());
      const size_t slash = rest.find('/');
      const std::string id_text = rest.substr(0, slash), what = slash == std::string::npos ? "" : rest.substr(slash);
      char* end = nullptr;
      const long long id = std::strtoll(id_text.c_str(), &end, 10);
      if (path.rfind("/api/v1/trials/", 0) != 0 || id_text.empty() || *end != '\0' || id <= 0)
        return Problem(req, http::status::not_found, "no resource " + path);
      const auto trial = storage::GetTrial(*db, id);
      if (!trial) return Problem(req, http::status::not_found, "no trial " + id_text);
      if (what.empty()) return Ok(req, "application/json", Json(*trial));
      if (what == "/frames") {
        v1::FrameList list;
        list.set_trial_id(id);
        biomech::Model model = state_->runtime->reference();
        v1::TrialSettings settings;
        (void)google::protobuf::util::JsonStringToMessage(trial->settings(), &settings);
        if (settings.scale_factors_size() == model.num_scale_factors) {
          Eigen::VectorXd k(model.num_scale_factors);
          for (int i = 0; i < k.size(); ++i) k[i] = settings.scale_factors(i);
          biomech::ApplyScaleFactors(k, &model);
        }
        biomech::KinematicsWorkspace kin(model);
        biomech::MuscleWorkspace mus(model);
        const double from = q.Double("from", -1e300), to = q.Double("to", 1e300);
        const int limit = static_cast<int>(q.Int("limit", 6000));
        const int64_t raw_id = trial->source_trial() ? trial->source_trial() : id;
        const std::vector<v1::RawFrame> raw = storage::ReadRawFrames(*db, raw_id, from, to, limit);
        size_t r = 0;
        for (v1::Frame& f : storage::ReadResultFrames(*db, id, from, to, limit)) {
          // The measured points from the raw frame (the finite ones, as the live frame has them).
          while (r < raw.size() && raw[r].number() < f.number()) ++r;
          if (r < raw.size() && raw[r].number() == f.number())
            for (int c = 0; c + 2 < raw[r].points_size(); c += 3)
              if (std::isfinite(raw[r].points(c)) && std::isfinite(raw[r].points(c + 1)) && std::isfinite(raw[r].points(c + 2)))
                for (int i = 0; i < 3; ++i) f.add_points(raw[r].points(c + i));
          if (f.coordinates_size() == model.num_dofs) {
            Eigen::VectorXd z(model.num_dofs);
            for (int j = 0; j < z.size(); ++j) z[j] = f.coordinates(j);
            pipeline::FillGeometry(model, z, &kin, &mus, &f);
          }
          *list.add_frames() = std::move(f);
        }
        if (q.Get("format") == "protobuf") return Ok(req, "application/x-protobuf", list.SerializeAsString());
        return Ok(req, "application/json", Json(list));
      }
      if (what == "/export") {
        storage::ExportOptions eo;
        eo.what = storage::ParseExportWhat(q.Get("what").empty() ? "kinematics" : q.Get("what"));
        eo.format = storage::ParseExportFormat(q.Get("format").empty() ? "sto" : q.Get("format"));
        eo.per_kg = q.Get("per_kg") == "1" || q.Get("per_kg") == "true";
        const std::string body = storage::ExportTrial(*db, id, ExportNamesOf(state_->runtime->reference()), eo);
        const std::string file = storage::ExportFileName(id, eo);
        storage::Audit(*db, user.name, "export", file);
        const char* type = eo.format == storage::ExportFormat::kCsv   ? "text/csv; charset=utf-8"
                           : eo.format == storage::ExportFormat::kC3d ? "application/octet-stream"
                                                                       : "text/plain; charset=utf-8";
        auto res = Ok(req, type, body);
        res.set(http::field::content_disposition, "attachment; filename=\"" + file + "\"");
        return res;
      }
      return Problem(req, http::status::not_found, "no resource " + path);
    } catch (const std::invalid_argument& e) {
      return Problem(req, http::status::bad_request, e.what());
    }
  }

  // POST /api/v1/login {"name": …, "password": …}: a session cookie and the caller's role.
  http::response<http::string_body> Login(const http::request<http::string_body>& req) {
    storage::Database* db = state_->options.db;
    v1::LoginRequest login;
    if (!google::protobuf::util::JsonStringToMessage(req.body(), &login).ok())
      return Problem(req, http::status::bad_request, "expected {\"name\": …, \"password\": …}");
    v1::SessionInfo info;
    if (!db) {  // demo: nothing to log in to
      info.set_name("demo"), info.set_role("operator"), info.set_demo(true);
      return Ok(req, "application/json", Json(info));
    }
    const auto user = storage::CheckPassword(*db, login.name(), login.password());
    if (!user) {
      storage::Audit(*db, login.name(), "login_failed");
      return Problem(req, http::status::unauthorized, "wrong name or password");
    }
    const double ttl = 3600 * state_->options.session_hours;
    const std::string token = storage::IssueToken(*db, *user, storage::TokenKind::kSession, ttl);
    storage::Audit(*db, user->name, "login");
    info.set_name(user->name), info.set_role(storage::ToString(user->role));
    auto res = Ok(req, "application/json", Json(info));
    res.set(http::field::set_cookie, SessionCookie(token, ttl, state_->tls != nullptr));
    return res;
  }

  void Send(http::response<http::string_body> res, bool close) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
    http::async_write(stream_, *sp, [self = this->shared_from_this(), sp, close](beast::error_code ec, size_t) {
      if (ec || close) return self->Close();
      self->Read();
    });
  }

  Stream stream_;
  beast::flat_buffer buffer_;
  std::shared_ptr<Server::State> state_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

namespace {
void Accept(std::shared_ptr<Server::State> state) {
  state->acceptor->async_accept(net::make_strand(state->ioc), [state](beast::error_code ec, tcp::socket s) {
    if (!state->acceptor->is_open()) return;
    if (!ec) {
      beast::error_code ignored;
      s.set_option(tcp::no_delay(true), ignored);  // no Nagle: frames leave at once
      if (state->tls)
        std::make_shared<HttpSession<TlsStream>>(TlsStream(std::move(s), *state->tls), state)->Run();
      else
        std::make_shared<HttpSession<beast::tcp_stream>>(beast::tcp_stream(std::move(s)), state)->Run();
    }
    Accept(state);
  });
}
}  // namespace

std::pair<int, std::string> Server::State::Command(const v1::Command& c, const storage::User& user) {
  storage::Recorder* rec = options.recorder;
  storage::Database* audit = options.db;
  if (c.has_reinitialize()) {
    runtime->Reinitialize();
    Event("reinitialized", "by " + user.name);
    return {200, "{}"};
  }
  if (c.has_start_recording() || c.has_stop_recording()) {
    if (!rec) return {409, "this server records nothing: start it with a database (--db)"};
    try {
      if (c.has_start_recording()) {
        storage::TrialSpec spec;
        spec.name = c.start_recording().trial_name().empty() ? "trial" : c.start_recording().trial_name();
        spec.operator_name = user.name;
        {
          std::lock_guard<std::mutex> lock(mu);
          spec.subject_code = chosen_subject;
        }
        spec.camera_rate = runtime->camera_rate();
        spec.filter = pipeline::ToString(runtime->filter());
        spec.settings = Json(runtime->settings());
        const int64_t id = rec->Start(spec);
        if (audit) storage::Audit(*audit, user.name, "recording_started", "trial " + std::to_string(id));
        Event("recording_started", "trial " + std::to_string(id) + " \"" + spec.name + "\" by " + user.name);
        return {200, "{\"trialId\":\"" + std::to_string(id) + "\"}"};
      }
      const int64_t id = rec->stats().trial_id;
      if (!id) return {409, "not recording"};
      rec->Stop(Json(runtime->settings()));
      if (audit) storage::Audit(*audit, user.name, "recording_stopped", "trial " + std::to_string(id));
      Event("recording_stopped", "trial " + std::to_string(id));
      return {200, "{\"trialId\":\"" + std::to_string(id) + "\"}"};
    } catch (const storage::DatabaseError& e) {
      return {409, e.what()};
    }
  }
  if (c.has_choose_subject() || c.has_recalibrate()) {
    if (!audit) return {409, "this server stores no subjects: start it with a database (--db)"};
    if (c.has_recalibrate()) {
      runtime->Recalibrate();
      storage::Audit(*audit, user.name, "recalibrate", runtime->status().subject());
      Event("recalibrating", "by " + user.name);
      return {200, "{}"};
    }
    const std::string& code = c.choose_subject().code();
    const auto subject = storage::FindSubject(*audit, code);
    if (!subject) return {404, "no subject " + code + " (create it: POST /api/v1/subjects)"};
    std::optional<biomech::Model> calibrated;
    if (const auto cal = storage::LatestCalibration(*audit, code)) {
      calibrated = runtime->reference();
      try {
        v1::Subject s = *cal;
        if (subject->mass() > 0) s.set_mass(subject->mass());
        pipeline::ApplySubject(s, &*calibrated);
      } catch (const std::runtime_error& e) {  // e.g. another protocol: scale anew
        calibrated.reset();
        Event("calibration_unusable", e.what());
      }
    }
    const bool stored = calibrated.has_value();
    runtime->ChooseSubject(code, subject->mass(), std::move(calibrated));
    {
      std::lock_guard<std::mutex> lock(mu);
      chosen_subject = code;
    }
    storage::Audit(*audit, user.name, "choose_subject", code);
    Event("subject_chosen", code + (stored ? ": stored calibration" : ": to be scaled"));
    return {200, std::string("{\"calibration\":\"") + (stored ? "stored" : "to be scaled") + "\"}"};
  }
  return {400, "an empty command"};
}

void Server::State::StoreNewCalibrations() {
  if (!options.db) return;
  const pipeline::Runtime::Calibration c = runtime->last_calibration();
  if (c.generation <= stored_generation || c.subject.empty()) return;
  stored_generation = c.generation;
  try {
    storage::StoreCalibration(*options.db, c.subject, c.calibration);
    storage::Audit(*options.db, "server", "calibration_stored", c.subject);
    ++calibrations_stored;
    Event("calibration_stored", c.subject);
  } catch (const storage::DatabaseError& e) {
    Event("calibration_not_stored", e.what());
  }
}

void CalibrationTimer(std::shared_ptr<Server::State> state) {
  state->calibration_timer->expires_after(std::chrono::milliseconds(250));
  state->calibration_timer->async_wait([state](beast::error_code ec) {
    if (ec) return;
    state->StoreNewCalibrations();
    CalibrationTimer(state);
  });
}

void Server::State::Event(const std::string& kind, const std::string& message) {
  v1::ServerMessage m;
  m.mutable_event()->set_kind(kind);
  m.mutable_event()->set_message(message);
  auto bytes = std::make_shared<const std::string>(m.SerializeAsString());
  std::lock_guard<std::mutex> lock(mu);
  for (LiveClient* s : sessions) s->Send(bytes);
}

Server::Server(pipeline::Runtime* runtime, const ServerOptions& options)
    : state_(std::make_shared<State>()) {
  state_->runtime = runtime;
  state_->options = options;
}

Server::~Server() { Stop(); }

uint16_t Server::Start() {
  const ServerOptions& o = state_->options;
  if (!o.tls_certificate.empty() || !o.tls_private_key.empty()) {
    auto ctx = std::make_unique<net::ssl::context>(net::ssl::context::tls_server);
    ctx->set_options(net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 |
                     net::ssl::context::no_sslv3 | net::ssl::context::no_tlsv1 | net::ssl::context::no_tlsv1_1);
    try {
      ctx->use_certificate_chain_file(o.tls_certificate);
      ctx->use_private_key_file(o.tls_private_key, net::ssl::context::pem);
    } catch (const boost::system::system_error& e) {
      throw std::runtime_error("TLS: cannot use certificate " + o.tls_certificate + " and key " +
                               o.tls_private_key + ": " + e.what());
    }
    state_->tls = std::move(ctx);
  }
  const tcp::endpoint ep(net::ip::make_address(state_->options.bind), state_->options.port);
  state_->acceptor = std::make_unique<tcp::acceptor>(net::make_strand(state_->ioc));
  state_->acceptor->open(ep.protocol());
  state_->acceptor->set_option(net::socket_base::reuse_address(true));
  state_->acceptor->bind(ep);
  state_->acceptor->listen(net::socket_base::max_listen_connections);
  Accept(state_);
  if (o.db) state_->reprocessor = std::make_unique<Reprocessor>(o.db->path(), state_->runtime->reference());
  state_->calibration_timer = std::make_unique<net::steady_timer>(state_->ioc);
  CalibrationTimer(state_);
  for (int i = 0; i < std::max(1, state_->options.threads); ++i)
    state_->threads.emplace_back([s = state_] {
      pipeline::RaiseToRealtime(10);  // below the pipeline: frames leave as soon as they exist
      s->ioc.run();
    });
  return state_->acceptor->local_endpoint().port();
}

void Server::Stop() {
  if (state_->threads.empty()) return;
  net::post(state_->ioc, [s = state_] {
    beast::error_code ec;
    s->acceptor->close(ec);
    s->calibration_timer->cancel();
  });
  state_->ioc.stop();
  for (auto& t : state_->threads) t.join();
  state_->threads.clear();
}

v1::Status Server::status() const { return StatusOf(*state_); }

storage::ExportNames ExportNamesOf(const biomech::Model& m) {
  storage::ExportNames n;
  n.coordinates = m.dof_names;
  n.efforts = biomech::EffortNames(m);
  for (const auto& mu : m.muscles) n.muscles.push_back(mu.name);
  for (const auto& mk : m.markers) n.markers.push_back(mk.name);
  for (const auto& p : m.force_plates) {
    const biomech::PlateFrame f = biomech::CalcPlateFrame(p);
    n.plates.push_back({p.corners, p.origin, f.center_W, f.R_WP});
  }
  for (int f : m.feet) n.feet.push_back(m.bodies[f].name);
  return n;
}

void Server::Broadcast(std::shared_ptr<const std::string> message, Clock::time_point arrival) {
  std::lock_guard<std::mutex> lock(state_->mu);
  for (LiveClient* s : state_->sessions) s->Send(message, arrival);
}

}  // namespace myolive::api
