// Subject files (myolive.v1.Subject JSON, or the SynthInfo that `synth` writes) applied to a
// model: its scale factors and mass.
#pragma once

#include <string>

#include "myolive/v1/subject.pb.h"
#include "server/biomech/model.h"
#include "server/pipeline/calibration.h"

namespace myolive::app {

v1::Subject LoadSubjectFile(const std::string& path);
using pipeline::ApplySubject;

}  // namespace myolive::app
