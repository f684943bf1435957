// libFuzzer target: what the REST layer parses of a request itself (Beast parses the HTTP):
// the target's path against the route patterns, its query string with checked numbers, the
// session cookie and the WebSocket origin check. Input: target, cookie, origin and host lines.
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "server/api/http_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::string target, cookie, origin, host;
  std::getline(in, target), std::getline(in, cookie), std::getline(in, origin), std::getline(in, host);
  const std::string path = target.substr(0, target.find('?'));
  for (const char* p : {"/api/v1/trials/{id}", "/api/v1/trials/{id}/frames", "/api/v1/trials", "/api/v1/status"}) {
    int64_t id = 0;
    if (myolive::api::MatchPath(p, path, &id) && std::string(p).find("{id}") != std::string::npos && id <= 0) __builtin_trap();
  }
  const myolive::api::Query q(target);
  (void)q.Get("format"), (void)q.Flag("per_kg");
  try {
    (void)q.Int("limit", 0);
  } catch (const std::invalid_argument&) {
  }
  try {
    (void)q.Double("from", 0);
  } catch (const std::invalid_argument&) {
  }
  myolive::api::Request req;
  if (!cookie.empty()) req.set(myolive::api::http::field::cookie, cookie);
  if (!origin.empty()) req.set(myolive::api::http::field::origin, origin);
  req.set(myolive::api::http::field::host, host);
  (void)myolive::api::CookieToken(req);
  (void)myolive::api::SameOrigin(req);
  return 0;
}
