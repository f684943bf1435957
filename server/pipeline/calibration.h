// A subject's calibration (scale factors, adjusted marker offsets, mass) applied to a model, and
// taken from a scaled one: what stored subjects, `--subject` files and the server share.
#pragma once

#include "myolive/v1/subject.pb.h"
#include "server/biomech/model.h"

namespace myolive::pipeline {

// Scale factors (and marker offsets when present for this protocol) and the body-segment
// parameters for the subject's mass. Throws std::runtime_error on a mismatch or implausible values.
void ApplySubject(const v1::Subject& subject, biomech::Model* model);
// The calibration of a scaled model, for storing.
v1::Subject SubjectFromModel(const biomech::Model& model, const std::string& code, double mass);

}  // namespace myolive::pipeline
