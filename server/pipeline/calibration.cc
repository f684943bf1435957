#include "server/pipeline/calibration.h"

#include <stdexcept>
#include <string>

#include "server/biomech/body_parameters.h"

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

}  // namespace myolive::pipeline
