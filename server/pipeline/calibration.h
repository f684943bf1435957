// A subject's calibration (scale factors, adjusted marker offsets, mass) applied to a model, and
// taken from a scaled one: what stored subjects, `--subject` files and the server share.
#pragma once

#include "myolive/v1/subject.pb.h"
#include "myolive/v1/summary.pb.h"
#include "server/biomech/model.h"
#include "server/biomech/scaling.h"

#include <vector>

namespace myolive::pipeline {

// Scale factors (and marker offsets when present for this protocol) and the body-segment
// parameters for the subject's mass. Throws std::runtime_error on a mismatch or implausible values.
void ApplySubject(const v1::Subject& subject, biomech::Model* model);
// The calibration of a scaled model, for storing.
v1::Subject SubjectFromModel(const biomech::Model& model, const std::string& code, double mass);

// Per segment with protocol markers: the markers the calibration fitted (`fit`: 3·n_m, NaN not
// fitted), their residual at the fit's pose in the scaled model before the markers' adjustment,
// and what determined the segment's pose: "markers" (three non-collinear points with its joint
// centre), "pose prior" (the static's known pose: `prior` true), "undetermined", or "missing"
// (none of its markers seen: `missing` names them).
std::vector<v1::SegmentCalibration> DescribeCalibration(const biomech::Model& reference,
                                                        const biomech::ScalingResult& scaling,
                                                        const Eigen::VectorXd& fit, bool prior);
// Throws std::runtime_error naming the segment and its markers when one could not be calibrated.
void RequireCalibrated(const std::vector<v1::SegmentCalibration>& segments, const biomech::Model& reference);

}  // namespace myolive::pipeline
