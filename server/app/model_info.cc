// `myolive model info [FILE] [--protocol NAME|FILE]`
#include <google/protobuf/util/json_util.h>

#include <iostream>

#include "myolive/v1/info.pb.h"
#include "server/app/cli.h"
#include "server/biomech/observability.h"
#include "server/models/model_loader.h"

namespace myolive::app {

int RunModelInfo(const std::vector<std::string>& argv) {
  const Args args(argv, {"--protocol"}, {});
  if (args.positional.size() > 1) throw UsageError("model info takes at most one FILE");
  const v1::ModelSpec spec = args.positional.empty()
                                 ? models::DefaultModelSpec()
                                 : models::LoadModelSpecFile(args.positional[0]);
  const biomech::Model model = models::BuildModelWithProtocolArg(spec, args.get("--protocol"));

  v1::ModelInfo info;
  info.set_name(model.name);
  info.set_version(model.version);
  info.set_bodies(model.num_bodies());
  info.set_dofs(model.num_dofs);
  info.set_scale_factors(model.num_scale_factors);
  info.set_protocol(model.protocol);
  info.set_markers(model.num_markers());
  for (int j : biomech::FindUnobservedDofs(model)) info.add_unobserved_dofs(model.dof_names[j]);
  std::vector<int> count(model.num_bodies(), 0);
  for (const auto& m : model.markers) ++count[m.body];
  double mass = 0;
  for (int b = 0; b < model.num_bodies(); ++b) {
    if (count[b] == 0) info.add_bodies_without_markers(model.bodies[b].name);
    mass += model.bodies[b].mass;
  }
  info.set_mass(mass);
  for (const auto& p : spec.protocols()) info.add_protocols(p.name());
  info.set_force_plates(model.force_plates.size());
  info.set_muscles(spec.muscles_size());
  for (const auto& n : model.dof_names) info.add_dof_names(n);

  google::protobuf::util::JsonPrintOptions opt;
  opt.always_print_primitive_fields = true;
  opt.preserve_proto_field_names = true;
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(info, &json, opt);
  std::cout << json << "\n";
  return 0;
}

}  // namespace myolive::app
