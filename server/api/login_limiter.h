// Login abuse (live-stream issue): failed logins back off exponentially per account and per
// client address, and the Argon2id cost is paid at most a bounded number of times per second
// in total. Thread-safe; its memory is bounded (old entries are forgotten).
#pragma once

#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>
#include <unordered_map>

namespace myolive::api {

struct LoginLimits {
  int account_free_failures = 5;   // failures before an account backs off
  int address_free_failures = 20;  // failures (any account) before an address backs off
  std::chrono::milliseconds backoff{1000};        // after the free failures; doubles per failure
  std::chrono::milliseconds max_backoff{15 * 60 * 1000};
  double checks_per_second = 4;  // password hashes, all callers together
  size_t max_entries = 10000;    // accounts and addresses remembered
};

class LoginLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  explicit LoginLimiter(const LoginLimits& limits = {});

  // Before a password is checked: zero when it may be (a hash is then spent), else how long the
  // caller must wait (the account or the address backs off, or the hashes of this second are
  // spent). `why` says which.
  Clock::duration Admit(const std::string& account, const std::string& address, const char** why,
                        Clock::time_point now = Clock::now());
  void Failed(const std::string& account, const std::string& address, Clock::time_point now = Clock::now());
  // A correct password: the account's failures are forgotten (the address's are not).
  void Succeeded(const std::string& account);

 private:
  struct Entry {
    int failures = 0;
    Clock::time_point until{}, last{};
  };
  void Fail(std::unordered_map<std::string, Entry>* map, const std::string& key, int free, Clock::time_point now);
  void Forget(std::unordered_map<std::string, Entry>* map, Clock::time_point now);
  const LoginLimits limits_;
  std::mutex mu_;
  std::unordered_map<std::string, Entry> accounts_, addresses_;
  double tokens_;
  Clock::time_point refilled_;
};

}  // namespace myolive::api
