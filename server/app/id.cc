// `myolive id --kinematics FILE --forces FILE --out DIR [--subject FILE] [--model FILE]`
#include <filesystem>
#include <iostream>

#include "drivers/replay/forces_file.h"
#include "drivers/replay/kinematics_file.h"
#include "server/app/cli.h"
#include "server/app/subject_file.h"
#include "server/biomech/inverse_dynamics.h"
#include "server/biomech/force_plates.h"
#include "server/models/model_loader.h"

namespace myolive::app {

int RunInverseDynamics(const std::vector<std::string>& argv) {
  const Args a(argv, {"--kinematics", "--forces", "--out", "--subject", "--model", "--forces-up"},
               {});
  if (!a.positional.empty()) throw UsageError("unexpected argument '" + a.positional[0] + "'");
  if (!a.has("--kinematics") || !a.has("--out"))
    throw UsageError("id needs --kinematics and --out");
  const v1::ModelSpec spec =
      a.has("--model") ? models::LoadModelSpecFile(a.get("--model")) : models::DefaultModelSpec();
  biomech::Model model = models::BuildModel(spec);
  if (a.has("--subject")) {
    ApplySubject(LoadSubjectFile(a.get("--subject")), &model);
  } else {
    std::cerr << "id: no --subject: using the reference (unscaled) model\n";
  }
  const std::string up_arg = a.get("--forces-up", "y");
  if (up_arg != "y" && up_arg != "z") throw UsageError("--forces-up takes y or z");
  const replay::Kinematics kin_in =
      replay::KinematicsFromStorage(model, files::ReadStorageFile(a.get("--kinematics")));
  replay::PlateForces forces;
  if (a.has("--forces"))
    forces = replay::PlateForcesFromStorage(model, files::ReadStorageFile(a.get("--forces")),
                                            up_arg == "y" ? files::UpAxis::kY : files::UpAxis::kZ);

  biomech::KinematicsWorkspace kin(model);
  biomech::DynamicsWorkspace dyn(model);
  biomech::PlateAssignment assignment;
  std::vector<biomech::PlateSample> samples(model.force_plates.size());
  files::TimeSeries out;
  out.name = "torques";
  out.time = kin_in.time;
  out.labels = biomech::EffortNames(model);
  out.data.resize(kin_in.time.size(), model.num_dofs);
  out.metadata = {{"units", "N*m (joint moments, parent axes); residual force N and moment N*m"},
                  {"axes", "myolive: x forward, y left, z up"}};
  double worst = 0;
  for (size_t f = 0; f < kin_in.time.size(); ++f) {
    if (!forces.time.empty()) forces.At(kin_in.time[f], &samples);
    biomech::SolveInverseDynamicsWithPlates(
        model, kin_in.z.row(f).transpose(), kin_in.zd.row(f).transpose(),
        kin_in.zdd.row(f).transpose(), samples.data(),
        forces.time.empty() ? 0 : static_cast<int>(samples.size()), &kin, &dyn, &assignment);
    out.data.row(f) = dyn.T;
    worst = std::max(worst, dyn.T.head<3>().norm());
  }
  std::filesystem::create_directories(a.get("--out"));
  files::WriteStorageFile(a.get("--out") + "/torques.sto", out);
  std::cerr << "id: " << out.num_rows() << " frames; largest residual force " << worst << " N\n";
  return 0;
}

}  // namespace myolive::app
