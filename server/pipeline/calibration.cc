#include "server/pipeline/calibration.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "server/biomech/body_parameters.h"
#include "server/biomech/kinematics.h"

namespace myolive::pipeline {

void ApplySubject(const v1::Subject& subject, biomech::Model* model) {
  if (subject.scale_factors_size() != model->num_scale_factors)
    throw std::runtime_error("subject " + subject.code() + ": expected " +
                             std::to_string(model->num_scale_factors) + " scale factors, got " +
                             std::to_string(subject.scale_factors_size()));
  Eigen::VectorXd k(model->num_scale_factors);
  for (int i = 0; i < k.size(); ++i) {
    k[i] = subject.scale_factors(i);
    if (!(k[i] > 0.2 && k[i] < 5))
      throw std::runtime_error("subject " + subject.code() + ": scale factor k" +
                               std::to_string(i + 1) + " = " + std::to_string(k[i]) +
                               " is outside (0.2, 5)");
  }
  if (!(subject.mass() >= 0 && subject.mass() < 500))
    throw std::runtime_error("subject " + subject.code() + ": implausible mass");
  biomech::ApplyScaleFactors(k, model);
  if (subject.marker_offsets_size() != 0) {
    if (subject.marker_offsets_size() != 3 * model->num_markers() || subject.protocol() != model->protocol)
      throw std::runtime_error("subject " + subject.code() + ": its marker offsets are for protocol " +
                               subject.protocol() + ", not " + model->protocol);
    for (int m = 0; m < model->num_markers(); ++m)
      for (int c = 0; c < 3; ++c) model->markers[m].p_BM[c] = subject.marker_offsets(3 * m + c);
  }
  biomech::ScaleBodySegmentParameters(subject.mass(), model);
}

v1::Subject SubjectFromModel(const biomech::Model& model, const std::string& code, double mass) {
  v1::Subject s;
  s.set_code(code);
  s.set_mass(mass);
  for (int i = 0; i < model.k.size(); ++i) s.add_scale_factors(model.k[i]);
  s.set_model(model.name + " " + model.version);
  s.set_protocol(model.protocol);
  for (const auto& m : model.markers)
    for (int c = 0; c < 3; ++c) s.add_marker_offsets(m.p_BM[c]);
  return s;
}

std::vector<v1::SegmentCalibration> DescribeCalibration(const biomech::Model& reference,
                                                        const biomech::ScalingResult& scaling,
                                                        const Eigen::VectorXd& fit, bool prior) {
  biomech::Model scaled = reference;
  biomech::ApplyScaleFactors(scaling.k, &scaled);
  biomech::KinematicsWorkspace kin(scaled);
  biomech::CalcBodyPoses(scaled, scaling.z, &kin);
  biomech::CalcMarkerPositions(scaled, &kin);
  std::vector<v1::SegmentCalibration> out;
  for (int b = 0; b < scaled.num_bodies(); ++b) {
    std::vector<Eigen::Vector3d> points;  // fitted markers and the joint centre, body frame
    std::vector<int> own;
    double ss = 0;
    for (int i = 0; i < scaled.num_markers(); ++i) {
      if (scaled.markers[i].body != b) continue;
      own.push_back(i);
      const auto y = fit.segment<3>(3 * i);
      if (!y.allFinite()) continue;
      ss += (y - kin.m.segment<3>(3 * i)).squaredNorm();
      points.push_back(scaled.markers[i].p_BM);
    }
    if (own.empty()) continue;
    v1::SegmentCalibration& c = out.emplace_back();
    c.set_body(scaled.bodies[b].name);
    const int n = static_cast<int>(points.size());
    c.set_markers(n);
    c.set_residual_rms(n ? std::sqrt(ss / n) : 0);
    if (scaled.bodies[b].parent >= 0) points.push_back(Eigen::Vector3d::Zero());  // the joint centre
    // Non-collinear: some point 1 cm or more off the line through the two farthest apart.
    bool spread = false;
    if (points.size() >= 3) {
      size_t i0 = 0, i1 = 1;
      for (size_t i = 0; i < points.size(); ++i)
        for (size_t j = i + 1; j < points.size(); ++j)
          if ((points[i] - points[j]).norm() > (points[i0] - points[i1]).norm()) i0 = i, i1 = j;
      const Eigen::Vector3d u = (points[i1] - points[i0]).normalized();
      for (const auto& p : points) {
        const Eigen::Vector3d d = p - points[i0];
        spread |= (d - d.dot(u) * u).norm() > 0.01;
      }
    }
    const bool has_fixed = std::any_of(own.begin(), own.end(), [&](int i) { return !scaled.markers[i].placement_free; });
    if (n == 0 && has_fixed) c.set_determined_by("missing");
    else if (spread) c.set_determined_by("markers");
    else if (prior) c.set_determined_by("pose prior");
    else c.set_determined_by("undetermined");
  }
  return out;
}

void RequireCalibrated(const std::vector<v1::SegmentCalibration>& segments, const biomech::Model& reference) {
  for (const auto& c : segments) {
    if (c.determined_by() != "missing" && c.determined_by() != "undetermined") continue;
    std::string names;
    const biomech::BodyIndex b = reference.FindBody(c.body());
    for (const auto& m : reference.markers)
      if (m.body == b.value) names += (names.empty() ? "" : ", ") + m.name;
    throw std::runtime_error("calibration: segment " + c.body() + " cannot be calibrated: " +
                             (c.determined_by() == "missing" ? "none of its markers (" + names + ") is seen"
                                                             : "its markers (" + names + ") leave its pose undetermined"));
  }
}

}  // namespace myolive::pipeline
