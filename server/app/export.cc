// `myolive export --db FILE --trial N [--what W] [--format F] [--per-kg] --out FILE`: a recorded
// trial as TRC, MOT/STO or CSV (storage/export.h), the same files as REST's /export.
#include <fstream>
#include <iostream>

#include "server/app/cli.h"
#include "server/api/server.h"
#include "server/models/model_loader.h"
#include "storage/export.h"
#include "storage/users.h"

namespace myolive::app {

int RunExport(const std::vector<std::string>& argv) {
  const Args a(argv, {"--db", "--trial", "--what", "--format", "--out", "--model", "--protocol"}, {"--per-kg"});
  if (!a.has("--db") || !a.has("--trial") || !a.has("--out"))
    throw UsageError("export needs --db FILE --trial N --out FILE");
  const v1::ModelSpec spec = a.has("--model") ? models::LoadModelSpecFile(a.get("--model")) : models::DefaultModelSpec();
  const biomech::Model m = models::BuildModelWithProtocolArg(spec, a.get("--protocol"));
  const storage::ExportNames n = api::ExportNamesOf(m);
  storage::ExportOptions o;
  o.what = storage::ParseExportWhat(a.get("--what", "kinematics"));
  o.format = storage::ParseExportFormat(a.get("--format", "sto"));
  o.per_kg = a.has("--per-kg");
  storage::Database db(a.get("--db"));
  const std::string body = storage::ExportTrial(db, a.integer("--trial", 0, 1), n, o);
  std::ofstream out(a.get("--out"), std::ios::binary);
  if (!(out << body)) throw std::runtime_error(a.get("--out") + ": cannot write");
  storage::Audit(db, "cli", "export", storage::ExportFileName(a.integer("--trial", 0, 1), o));
  std::cerr << "export: " << a.get("--out") << "\n";
  return 0;
}

}  // namespace myolive::app
