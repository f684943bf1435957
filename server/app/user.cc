// `myolive user add NAME --role admin|operator|reviewer --db FILE` (password from standard
// input), `user list --db FILE`, `user remove NAME --db FILE`,
// `user token NAME --db FILE [--days N] [--label TEXT]` (an API token for scripts).
#include <iostream>

#include "server/app/cli.h"
#include "storage/users.h"

namespace myolive::app {

int RunUser(const std::vector<std::string>& argv) {
  if (argv.empty()) throw UsageError("user takes add, list, remove or token");
  const std::string verb = argv[0];
  const Args a({argv.begin() + 1, argv.end()}, {"--db", "--role", "--days", "--label"}, {});
  if (!a.has("--db")) throw UsageError("user " + verb + " needs --db FILE");
  storage::Database db(a.get("--db"));
  auto name = [&] {
    if (a.positional.size() != 1) throw UsageError("user " + verb + " takes one NAME");
    return a.positional[0];
  };
  if (verb == "list") {
    for (const auto& u : storage::ListUsers(db)) std::cout << u.name << "\t" << storage::ToString(u.role) << "\n";
    return 0;
  }
  if (verb == "add") {
    const std::string n = name();
    const auto role = storage::ParseRole(a.get("--role", ""));
    if (!role) throw UsageError("--role takes admin, operator or reviewer");
    std::cerr << "password for " << n << " (from standard input): ";
    std::string password;
    std::getline(std::cin, password);
    std::cerr << "\n";
    storage::AddUser(db, n, *role, password);
    storage::Audit(db, "cli", "user_add", n + " as " + storage::ToString(*role));
    std::cerr << "user: added " << n << " (" << storage::ToString(*role) << ")\n";
    return 0;
  }
  if (verb == "remove") {
    const std::string n = name();
    if (!storage::RemoveUser(db, n)) throw std::runtime_error("no user " + n);
    storage::Audit(db, "cli", "user_remove", n);
    std::cerr << "user: removed " << n << "\n";
    return 0;
  }
  if (verb == "token") {
    const std::string n = name();
    for (const auto& u : storage::ListUsers(db))
      if (u.name == n) {
        const double days = a.number("--days", 90, 0.001, 36500);
        std::cout << storage::IssueToken(db, u, storage::TokenKind::kApi, days * 86400, a.get("--label", "")) << "\n";
        storage::Audit(db, "cli", "token_issued", n);
        return 0;
      }
    throw std::runtime_error("no user " + n);
  }
  throw UsageError("user takes add, list, remove or token, not '" + verb + "'");
}

}  // namespace myolive::app
