// `myolive import-osim FILE --out FILE [--model FILE]`: muscle paths from an OpenSim model,
// mapped onto our skeleton, as a myolive.v1.MuscleSet JSON file.
#include <google/protobuf/util/json_util.h>

#include <fstream>
#include <iostream>

#include "server/app/cli.h"
#include "server/models/model_loader.h"
#include "server/models/osim_import.h"

namespace myolive::app {

int RunImportOsim(const std::vector<std::string>& argv) {
  const Args a(argv, {"--out", "--model"}, {});
  if (a.positional.size() != 1) throw UsageError("import-osim takes one .osim FILE");
  if (!a.has("--out")) throw UsageError("import-osim needs --out FILE");
  const v1::ModelSpec spec =
      a.has("--model") ? models::LoadModelSpecFile(a.get("--model")) : models::DefaultModelSpec();
  const biomech::Model model = models::BuildModel(spec, std::string_view());
  models::OsimImportReport report;
  const v1::MuscleSet set =
      models::ImportOsimMuscles(a.positional[0], model, models::Gait2392Mapping(), &report);
  // The result must load: validate it as part of the model before writing.
  v1::ModelSpec check = spec;
  check.clear_muscles();
  for (const auto& m : set.muscles()) *check.add_muscles() = m;
  models::ValidateModelSpec(check);
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = true;
  o.preserve_proto_field_names = false;
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(set, &json, o);
  std::ofstream out(a.get("--out"));
  if (!(out << json)) throw std::runtime_error(a.get("--out") + ": cannot write");
  std::cerr << "import-osim: " << report.muscles_imported << " of " << report.muscles_read
            << " muscles imported";
  if (!report.skipped.empty()) {
    std::cerr << "; skipped (points on unmapped bodies):";
    for (const auto& s : report.skipped) std::cerr << " " << s;
  }
  std::cerr << "\n";
  return 0;
}

}  // namespace myolive::app
