#include "server/app/offline.h"

#include <google/protobuf/util/json_util.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "server/biomech/body_parameters.h"
#include "formats/opensim_files.h"
#include "storage/gait_tables.h"


namespace myolive::app {

std::string ToJson(const google::protobuf::Message& m, bool pretty) {
  google::protobuf::util::JsonPrintOptions opt;
  opt.add_whitespace = pretty;
  opt.preserve_proto_field_names = true;
  opt.always_print_primitive_fields = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(m, &out, opt);
  return out;
}

void WriteMuscleFiles(const biomech::Model& model, const OfflineOutput& out, const std::string& dir) {
  if (model.num_muscles() == 0) return;
  files::TimeSeries a;
  a.name = "muscle_activations";
  a.time = out.time;
  for (const auto& m : model.muscles) a.labels.push_back(m.name);
  a.data = out.activations;
  a.metadata = {{"units", "F/F0 (static optimization, 2023 paper Eq. 22)"}};
  files::WriteStorageFile(dir + "/muscles.sto", a);
  files::TimeSeries r;
  r.name = "joint_reactions";
  r.time = out.time;
  const std::vector<int> bodies = biomech::ReactionBodies(model);
  const double weight = biomech::TotalMass(model) * model.gravity.norm();
  for (const char* unit : {"", "_bw"})
    for (int b : bodies)
      for (const char* c : {"_fx", "_fy", "_fz", "_mx", "_my", "_mz"})
        r.labels.push_back(model.bodies[b].joint_name + "_on_" + model.bodies[b].name + c + unit);
  r.data.resize(out.reactions.rows(), 2 * out.reactions.cols());
  r.data << out.reactions, out.reactions / weight;
  r.metadata = {{"units", "N and N*m on the child about the joint centre, child axes; _bw: per body "
                          "weight (" + std::to_string(weight) + " N; moments per body weight, m)"}};
  files::WriteStorageFile(dir + "/reactions.sto", r);
}

void WriteEventsFile(const OfflineOutput& out, const std::string& dir) {
  std::ofstream f(dir + "/events.csv");
  f << "time,side,event,source\n";
  char line[96];
  for (const biomech::GaitEvent& e : out.events) {
    std::snprintf(line, sizeof line, "%.4f,%s,%s,%s\n", e.time, e.side == 0 ? "Right" : "Left",
                  biomech::ToString(e.kind), biomech::ToString(e.source));
    f << line;
  }
  if (!f) throw std::runtime_error("cannot write " + dir + "/events.csv");
}

void WriteGaitFiles(const OfflineOutput& out, const std::string& dir) {
  std::ofstream st(dir + "/steps.csv");
  storage::WriteStepsCsv(st, out.strides);
  if (!st) throw std::runtime_error("cannot write " + dir + "/steps.csv");
  std::vector<std::string> variables;
  const std::vector<std::string> names = biomech::ClinicalNames();
  for (int r = 0; r < biomech::kClinicalPerSide; ++r) variables.push_back(names[r].substr(1));
  std::vector<storage::CycleCurves> cycles;
  for (size_t i = 0; i < out.cycles.size(); ++i)
    cycles.push_back({out.cycles[i].stride.side, out.cycle_stride[i] + 1, out.cycles[i].curves});
  std::ofstream cy(dir + "/cycles.csv");
  storage::WriteCyclesCsv(cy, variables, cycles);
  if (!cy) throw std::runtime_error("cannot write " + dir + "/cycles.csv");
}

void WriteClinicalFile(const OfflineOutput& out, const std::string& dir, biomech::MomentFrame frame) {
  if (out.clinical.size() == 0) return;
  const char* axes = frame == biomech::MomentFrame::kDistal     ? "in the distal segment's anatomical axes"
                     : frame == biomech::MomentFrame::kProximal ? "in the proximal segment's anatomical axes"
                     : frame == biomech::MomentFrame::kGlobal   ? "in the progression frame's axes"
                                                                : "projected on the joint coordinate system's axes";
  files::TimeSeries c;
  c.name = "clinical";
  c.time = out.time;
  c.labels = biomech::ClinicalNames();
  c.data = out.clinical;
  c.metadata = {{"units", "deg (angles), N*m/kg (moments), W/kg (powers)"},
                {"convention", "Plug-in Gait: angles of the distal segment to the proximal (YXZ Cardan; "
                               "ankle YZX), pelvis and foot progression to the progression frame; flexion, "
                               "adduction, internal rotation, dorsiflexion, anterior tilt, obliquity up +"},
                {"moment_frame", std::string("internal moments on the distal segment about the joint centre, ") +
                                     axes + " (X sagittal: hip and knee extensor, ankle plantarflexor +; Y "
                                     "abductor +; Z external rotator +)"},
                {"power", "moment . relative angular velocity, generation +"}};
  files::WriteStorageFile(dir + "/clinical.sto", c);
}

}  // namespace myolive::app
