#include "server/api/http_util.h"

#include <google/protobuf/util/json_util.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace myolive::api {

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

Response Problem(const Request& req, http::status status, const std::string& detail) {
  Response res{status, req.version()};
  res.set(http::field::content_type, "application/problem+json");
  res.keep_alive(req.keep_alive());
  res.body() = "{\"title\":" + JsonString(std::string(http::obsolete_reason(status))) + ",\"status\":" +
               std::to_string(static_cast<int>(status)) + ",\"detail\":" + JsonString(detail) + "}";
  res.prepare_payload();
  return res;
}

Response Ok(const Request& req, const std::string& type, std::string body) {
  Response res{http::status::ok, req.version()};
  res.set(http::field::content_type, type);
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

namespace {
std::string Decode(const std::string& s) {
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
}  // namespace

Query::Query(const std::string& target) {
  const size_t q = target.find('?');
  if (q == std::string::npos) return;
  const std::string s = target.substr(q + 1);
  for (size_t p = 0; p <= s.size();) {
    const size_t amp = std::min(s.find('&', p), s.size());
    const std::string kv = s.substr(p, amp - p);
    const size_t eq = kv.find('=');
    if (!kv.empty())
      params_.emplace_back(Decode(kv.substr(0, eq)), eq == std::string::npos ? "" : Decode(kv.substr(eq + 1)));
    p = amp + 1;
  }
}

std::string Query::Get(const std::string& key) const {
  for (const auto& [k, v] : params_)
    if (k == key) return v;
  return "";
}

long long Query::Int(const std::string& key, long long fallback) const {
  const std::string v = Get(key);
  if (v.empty()) return fallback;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (*end != '\0' || errno == ERANGE)
    throw std::invalid_argument("parameter " + key + " must be an integer, got '" + v + "'");
  return x;
}

double Query::Double(const std::string& key, double fallback) const {
  const std::string v = Get(key);
  if (v.empty()) return fallback;
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (*end != '\0' || !std::isfinite(x))
    throw std::invalid_argument("parameter " + key + " must be a number, got '" + v + "'");
  return x;
}

bool Query::Flag(const std::string& key) const {
  const std::string v = Get(key);
  return v == "1" || v == "true";
}

bool MatchPath(const char* pattern, const std::string& path, int64_t* id) {
  const std::string pat = pattern;
  size_t p = 0, q = 0;
  while (p < pat.size() && q < path.size()) {
    if (pat.compare(p, 4, "{id}") == 0) {
      const size_t end = std::min(path.find('/', q), path.size());
      const std::string text = path.substr(q, end - q);
      if (text.empty() || text.size() > 18 || text.find_first_not_of("0123456789") != std::string::npos) return false;
      *id = std::stoll(text);
      if (*id <= 0) return false;
      p += 4, q = end;
      continue;
    }
    if (pat[p] != path[q]) return false;
    ++p, ++q;
  }
  return p == pat.size() && q == path.size();
}

std::string CookieToken(const Request& req) {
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

std::optional<storage::User> Authenticate(const Request& req, storage::Database* db) {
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

bool SameOrigin(const Request& req) {
  const auto origin = req.find(http::field::origin);
  if (origin == req.end()) return true;  // not a browser (scripts authenticate with a token)
  const std::string o(origin->value());
  const size_t scheme = o.find("://");
  return scheme != std::string::npos && o.substr(scheme + 3) == std::string(req[http::field::host]);
}

namespace {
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
}  // namespace

std::optional<Response> StaticFile(const Request& req, const std::string& root, const std::string& path) {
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
  Response res{http::status::ok, req.version()};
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

const char* const kIndexPage = R"(<!doctype html><html><head><meta charset="utf-8">
<title>myolive</title></head><body><h1>myolive</h1>
<p>Live frames: WebSocket <code>/ws/live</code> (binary <code>myolive.v1.ServerMessage</code>).
REST: <a href="/api/v1/status">/api/v1/status</a>, <a href="/api/v1/model">/api/v1/model</a>,
<a href="/api/v1/live/frame">/api/v1/live/frame</a>.</p>
<pre id="s"></pre><script>
setInterval(()=>fetch('/api/v1/status').then(r=>r.json()).then(j=>{
document.getElementById('s').textContent=JSON.stringify(j,null,1)}),1000);</script>
</body></html>)";

}  // namespace myolive::api
