// What every HTTP handler of the server shares: JSON through Protobuf's mapping, problem
// responses (RFC 9457), the query string, who is calling (session cookie or bearer token) and
// the origin check of WebSocket upgrades.
#pragma once

#include <boost/beast/http.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <google/protobuf/message.h>

#include "storage/database.h"
#include "storage/users.h"

namespace myolive::api {

namespace http = boost::beast::http;
using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;

// Protobuf's JSON mapping, every field printed.
std::string Json(const google::protobuf::Message& m);
std::string JsonString(const std::string& v);  // a quoted, escaped JSON string

Response Problem(const Request& req, http::status status, const std::string& detail);
Response Ok(const Request& req, const std::string& type, std::string body);

// The query string's parameters, percent-decoded; numbers are checked (std::invalid_argument
// naming the parameter).
class Query {
 public:
  explicit Query(const std::string& target);
  std::string Get(const std::string& key) const;
  long long Int(const std::string& key, long long fallback) const;
  double Double(const std::string& key, double fallback) const;
  bool Flag(const std::string& key) const;  // "1" or "true"

 private:
  std::vector<std::pair<std::string, std::string>> params_;
};

// The path matches a route's pattern ("/api/v1/trials/{id}/frames"): true, with the {id}
// segment (a positive integer of at most 18 digits) in *id. A malformed id matches nothing.
bool MatchPath(const char* pattern, const std::string& path, int64_t* id);

// The session cookie's token; empty when there is none.
std::string CookieToken(const Request& req);
// Who is calling: from a bearer token or the session cookie; the demo operator without a
// database; nullopt when unauthenticated.
std::optional<storage::User> Authenticate(const Request& req, storage::Database* db);
std::string SessionCookie(const std::string& token, double max_age_s, bool secure);
// A WebSocket upgrade must come from a page the server served: its Origin's host equals Host.
bool SameOrigin(const Request& req);
inline bool MayCommand(const storage::User& u) { return u.role != storage::Role::kReviewer; }

// A file of the web client under `root`, or nullopt. `path` is free of ".." and backslashes.
std::optional<Response> StaticFile(const Request& req, const std::string& root, const std::string& path);
// The small built-in page when there is no web client.
extern const char* const kIndexPage;

}  // namespace myolive::api
