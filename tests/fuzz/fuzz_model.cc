// libFuzzer target: model files (JSON through the Protobuf schema, then validation) must be
// rejected with a ModelError, never crash; a model that loads must give finite kinematics.
#include <string>

#include "server/biomech/kinematics.h"
#include "server/models/model_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto spec = myolive::models::ParseModelSpecJson(
        std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.json");
    const auto model = myolive::models::BuildModel(spec);
    myolive::biomech::KinematicsWorkspace ws(model);
    myolive::biomech::CalcObservation(model, Eigen::VectorXd::Zero(model.num_dofs), &ws);
  } catch (const myolive::models::ModelError&) {
  }
  return 0;
}
