#include "server/api/login_limiter.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace myolive::api {

LoginLimiter::LoginLimiter(const LoginLimits& limits)
    : limits_(limits), tokens_(std::max(1.0, limits.checks_per_second)), refilled_(Clock::now()) {}

LoginLimiter::Clock::duration LoginLimiter::Admit(const std::string& account, const std::string& address,
                                                  const char** why, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mu_);
  auto wait = [&](const std::unordered_map<std::string, Entry>& map, const std::string& key) {
    const auto it = map.find(key);
    return it != map.end() && it->second.until > now ? it->second.until - now : Clock::duration::zero();
  };
  if (const auto w = wait(accounts_, account); w > Clock::duration::zero()) {
    *why = "too many failed logins for this account";
    return w;
  }
  if (const auto w = wait(addresses_, address); w > Clock::duration::zero()) {
    *why = "too many failed logins from this address";
    return w;
  }
  // The bucket of password checks: refilled at checks_per_second, holding at most one second's.
  const double rate = limits_.checks_per_second;
  tokens_ = std::min(std::max(1.0, rate), tokens_ + rate * std::chrono::duration<double>(now - refilled_).count());
  refilled_ = now;
  if (tokens_ < 1) {
    *why = "the server checks no more passwords this second";
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>((1 - tokens_) / rate));
  }
  tokens_ -= 1;
  *why = "";
  return Clock::duration::zero();
}

void LoginLimiter::Fail(std::unordered_map<std::string, Entry>* map, const std::string& key, int free,
                        Clock::time_point now) {
  if (map->size() >= limits_.max_entries) Forget(map, now);
  Entry& e = (*map)[key];
  ++e.failures;
  e.last = now;
  if (e.failures >= free) {
    const int doublings = std::min(e.failures - free, 30);
    const auto backoff = std::min<Clock::duration>(limits_.max_backoff, limits_.backoff * (int64_t{1} << doublings));
    e.until = now + backoff;
  }
}

void LoginLimiter::Forget(std::unordered_map<std::string, Entry>* map, Clock::time_point now) {
  // Entries whose back-off is over and whose last failure is older than the longest back-off.
  std::erase_if(*map, [&](const auto& kv) { return kv.second.until <= now && now - kv.second.last > limits_.max_backoff; });
  if (map->size() >= limits_.max_entries) {  // still full (an attack from many names): the oldest half
    std::vector<Clock::time_point> last;
    for (const auto& [k, e] : *map) last.push_back(e.last);
    std::nth_element(last.begin(), last.begin() + last.size() / 2, last.end());
    const Clock::time_point median = last[last.size() / 2];
    std::erase_if(*map, [&](const auto& kv) { return kv.second.last < median; });
  }
}

void LoginLimiter::Failed(const std::string& account, const std::string& address, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mu_);
  Fail(&accounts_, account, limits_.account_free_failures, now);
  Fail(&addresses_, address, limits_.address_free_failures, now);
}

void LoginLimiter::Succeeded(const std::string& account) {
  std::lock_guard<std::mutex> lock(mu_);
  accounts_.erase(account);
}

}  // namespace myolive::api
