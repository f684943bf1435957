// Users, roles, login sessions and API tokens, and the audit log (server issue, section 5).
// Passwords are stored as Argon2id hashes (libsodium's crypto_pwhash_str); tokens are 256-bit
// random strings of which only the SHA-256 is stored.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "storage/database.h"

namespace myolive::storage {

enum class Role { kReviewer, kOperator, kAdmin };
const char* ToString(Role r);
std::optional<Role> ParseRole(std::string_view s);

struct User {
  int64_t id = 0;
  std::string name;
  Role role = Role::kReviewer;
};

// Throws DatabaseError on a duplicate name, std::invalid_argument on an empty name or a
// password shorter than 8 characters.
User AddUser(Database& db, const std::string& name, Role role, const std::string& password);
bool RemoveUser(Database& db, const std::string& name);
std::vector<User> ListUsers(Database& db);
// The user when the password is right; nullopt otherwise (also for unknown names).
std::optional<User> CheckPassword(Database& db, const std::string& name, const std::string& password);

enum class TokenKind { kSession, kApi };
// A new token for the user, valid for ttl seconds; returns the token (shown once).
std::string IssueToken(Database& db, const User& user, TokenKind kind, double ttl_s,
                       const std::string& label = "");
std::optional<User> UserForToken(Database& db, const std::string& token);
void RevokeToken(Database& db, const std::string& token);

void Audit(Database& db, const std::string& user, const std::string& action,
           const std::string& detail = "");

}  // namespace myolive::storage
