#include "server/app/subject_file.h"

#include <google/protobuf/util/json_util.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "server/biomech/body_parameters.h"

namespace myolive::app {

v1::Subject LoadSubjectFile(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open file");
  std::stringstream s;
  s << f.rdbuf();
  v1::SynthInfo info;
  if (google::protobuf::util::JsonStringToMessage(s.str(), &info).ok() && info.has_subject())
    return info.subject();
  v1::Subject subject;
  const auto st = google::protobuf::util::JsonStringToMessage(s.str(), &subject);
  if (!st.ok())
    throw std::runtime_error(path + ": not a subject file (myolive.v1.Subject JSON): " +
                             std::string(st.message()));
  return subject;
}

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
  biomech::ScaleBodySegmentParameters(subject.mass(), model);
}

}  // namespace myolive::app
