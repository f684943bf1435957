// Model files: parse (Protobuf's JSON mapping of myolive.v1.ModelSpec), validate, build.
// Every defect is reported as a ModelError naming the field and what is wrong, e.g.
//   bodies[2] "neck": joint.location: expected 3 values, got 2
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include "myolive/v1/model.pb.h"
#include "server/biomech/model.h"

namespace myolive::models {

struct ModelError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Parses JSON text; `source` names it in error messages (a path, or "<default>").
v1::ModelSpec ParseModelSpecJson(std::string_view json, std::string_view source);
v1::ModelSpec LoadModelSpecFile(const std::string& path);
v1::MarkerProtocol ParseProtocolJson(std::string_view json, std::string_view source);

// The default full-body model shipped with the server (server/models/fullbody18.json).
// The built-in model: fullbody18.json with the muscles of gait2392_muscles.json.
const v1::ModelSpec& DefaultModelSpec();
v1::MuscleSet ParseMuscleSetJson(std::string_view json, std::string_view source);

// Checks the whole spec (bodies, protocols, plates, muscles) and throws ModelError on the first
// defect found.
void ValidateModelSpec(const v1::ModelSpec& spec);

// Validates and builds the model with the named protocol (empty: the spec's default protocol,
// or none). Bodies are ordered parents first; the result is scaled with k = 1.
biomech::Model BuildModel(const v1::ModelSpec& spec, std::string_view protocol = {});
// The same with a protocol given separately (e.g. from `--protocol FILE`).
biomech::Model BuildModel(const v1::ModelSpec& spec, const v1::MarkerProtocol& protocol);

// `--protocol NAME|FILE`: an existing file is parsed as a MarkerProtocol, anything else is the
// name of one of the spec's protocols.
biomech::Model BuildModelWithProtocolArg(const v1::ModelSpec& spec, const std::string& arg);

}  // namespace myolive::models
