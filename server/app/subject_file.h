// Subject files (myolive.v1.Subject JSON, or the SynthInfo that `synth` writes) applied to a
// model: its scale factors and mass.
#pragma once

#include <string>

#include "myolive/v1/subject.pb.h"
#include "server/biomech/model.h"

namespace myolive::app {

v1::Subject LoadSubjectFile(const std::string& path);
// Throws std::runtime_error when the factor count does not match the model.
void ApplySubject(const v1::Subject& subject, biomech::Model* model);

}  // namespace myolive::app
