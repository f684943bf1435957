#include "server/app/subject_file.h"

#include <google/protobuf/util/json_util.h>

#include <fstream>
#include <sstream>
#include <stdexcept>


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

}  // namespace myolive::app
