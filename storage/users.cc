#include "storage/users.h"

#include <sodium.h>

#include <chrono>
#include <stdexcept>

namespace myolive::storage {

namespace {

void InitSodium() {
  static const bool ok = sodium_init() >= 0;
  if (!ok) throw std::runtime_error("libsodium failed to initialise");
}

std::string Hex(const unsigned char* p, size_t n) {
  std::string s(2 * n, '0');
  sodium_bin2hex(s.data(), s.size() + 1, p, n);
  return s;
}

std::string TokenHash(const std::string& token) {
  unsigned char h[crypto_hash_sha256_BYTES];
  crypto_hash_sha256(h, reinterpret_cast<const unsigned char*>(token.data()), token.size());
  return Hex(h, sizeof h);
}

double Now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

User FromRow(const Statement& s) {
  return {s.Int(0), s.Text(1), ParseRole(s.Text(2)).value_or(Role::kReviewer)};
}

}  // namespace

const char* ToString(Role r) {
  switch (r) {
    case Role::kReviewer: return "reviewer";
    case Role::kOperator: return "operator";
    case Role::kAdmin: return "admin";
  }
  return "?";
}

std::optional<Role> ParseRole(std::string_view s) {
  if (s == "reviewer") return Role::kReviewer;
  if (s == "operator") return Role::kOperator;
  if (s == "admin") return Role::kAdmin;
  return std::nullopt;
}

User AddUser(Database& db, const std::string& name, Role role, const std::string& password) {
  InitSodium();
  if (name.empty() || name.size() > 64) throw std::invalid_argument("a user name has 1 to 64 characters");
  if (password.size() < 8) throw std::invalid_argument("a password has at least 8 characters");
  char hash[crypto_pwhash_STRBYTES];
  if (crypto_pwhash_str_alg(hash, password.data(), password.size(), crypto_pwhash_OPSLIMIT_INTERACTIVE,
                            crypto_pwhash_MEMLIMIT_INTERACTIVE, crypto_pwhash_ALG_ARGON2ID13) != 0)
    throw std::runtime_error("out of memory hashing the password");
  Statement s = db.Prepare("INSERT INTO users (name, role, password_hash) VALUES (?, ?, ?)");
  s.Bind(1, name).Bind(2, std::string_view(ToString(role))).Bind(3, std::string_view(hash));
  try {
    s.Step();
  } catch (const DatabaseError&) {
    throw DatabaseError("user '" + name + "' exists already");
  }
  return {db.LastInsertId(), name, role};
}

bool RemoveUser(Database& db, const std::string& name) {
  Statement s = db.Prepare("DELETE FROM users WHERE name = ?");
  s.Bind(1, name).Step();
  return db.Changes() > 0;
}

std::vector<User> ListUsers(Database& db) {
  std::vector<User> out;
  Statement s = db.Prepare("SELECT id, name, role FROM users ORDER BY name");
  while (s.Step()) out.push_back(FromRow(s));
  return out;
}

std::optional<User> CheckPassword(Database& db, const std::string& name, const std::string& password) {
  InitSodium();
  Statement s = db.Prepare("SELECT id, name, role, password_hash FROM users WHERE name = ?");
  s.Bind(1, name);
  if (!s.Step()) {
    // Spend the same time as a real check, so that names cannot be probed by timing.
    static const std::string dummy = [] {
      char h[crypto_pwhash_STRBYTES] = {0};
      if (crypto_pwhash_str_alg(h, "x", 1, crypto_pwhash_OPSLIMIT_INTERACTIVE,
                                crypto_pwhash_MEMLIMIT_INTERACTIVE, crypto_pwhash_ALG_ARGON2ID13) != 0)
        return std::string();
      return std::string(h);
    }();
    if (crypto_pwhash_str_verify(dummy.c_str(), password.data(), password.size()) == 0) {
    }  // never matches a real user: the time spent is the point
    return std::nullopt;
  }
  const std::string hash = s.Text(3);
  if (crypto_pwhash_str_verify(hash.c_str(), password.data(), password.size()) != 0) return std::nullopt;
  return FromRow(s);
}

std::string IssueToken(Database& db, const User& user, TokenKind kind, double ttl_s,
                       const std::string& label) {
  InitSodium();
  unsigned char r[32];
  randombytes_buf(r, sizeof r);
  const std::string token = Hex(r, sizeof r);
  Statement s = db.Prepare("INSERT INTO tokens (hash, user_id, kind, label, expires) VALUES (?, ?, ?, ?, ?)");
  s.Bind(1, TokenHash(token)).Bind(2, user.id)
      .Bind(3, std::string_view(kind == TokenKind::kSession ? "session" : "api"))
      .Bind(4, label).Bind(5, Now() + ttl_s);
  s.Step();
  return token;
}

std::optional<User> UserForToken(Database& db, const std::string& token) {
  InitSodium();
  if (token.size() != 64) return std::nullopt;
  Statement s = db.Prepare(
      "SELECT users.id, users.name, users.role FROM tokens JOIN users ON users.id = tokens.user_id "
      "WHERE tokens.hash = ? AND tokens.expires > ?");
  s.Bind(1, TokenHash(token)).Bind(2, Now());
  if (!s.Step()) return std::nullopt;
  return FromRow(s);
}

void RevokeToken(Database& db, const std::string& token) {
  Statement s = db.Prepare("DELETE FROM tokens WHERE hash = ?");
  s.Bind(1, TokenHash(token)).Step();
}

void Audit(Database& db, const std::string& user, const std::string& action, const std::string& detail) {
  Statement s = db.Prepare("INSERT INTO audit_log (\"user\", action, detail) VALUES (?, ?, ?)");
  s.Bind(1, user).Bind(2, action).Bind(3, detail).Step();
}

}  // namespace myolive::storage
