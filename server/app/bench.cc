// `myolive bench [--json] [--duration S]`: per-stage timings of the pipeline on a standard
// virtual-lab take (gait, unlabeled, 10 % occlusion, 5 ghosts, seed 1).
#include <iostream>

#include "drivers/virtual_lab/live_source.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "server/app/cli.h"
#include "server/app/offline.h"
#include "server/models/model_loader.h"

namespace myolive::app {

int RunBench(const std::vector<std::string>& argv) {
  if (!argv.empty() && argv[0] == "pendulum") return RunBenchPendulum({argv.begin() + 1, argv.end()});
  if (!argv.empty() && argv[0] == "body") return RunBenchBody({argv.begin() + 1, argv.end()});
  const Args a(argv, {"--duration"}, {"--json"});
  vlab::SynthOptions o;
  o.motion = "gait";
  o.duration = a.number("--duration", 20, 0.01, 36000);
  o.occlusion = 0.1;
  o.ghosts = 5;
  o.unlabeled = true;
  const biomech::Model reference = models::BuildModel(models::DefaultModelSpec());
  const vlab::Take take = vlab::GenerateTake(reference, o);
  std::vector<InputFrame> frames;
  for (int f = 0; f < take.num_frames(); ++f) frames.push_back(vlab::SourceFrameOf(take, f));
  const OfflineOutput out = RunOffline(reference, pipeline::TrackerOptions(), frames, false);
  if (a.has("--json")) {
    // {"label":{"median_us":…,"p99_us":…,"samples":…},"ekf_k":…,"id":…,"muscles":…,
    //  "muscle_iterations":…,"pipeline":…,"init":…}
    std::string json = "{";
    for (const char* stage : {"label", "ekf_k", "id", "muscles", "muscle_iterations", "pipeline", "init"}) {
      if (json.size() > 1) json += ",";
      json += "\"" + std::string(stage) + "\":" + ToJson(out.summary.timings().at(stage), false);
    }
    std::cout << json << "}\n";
    return 0;
  }
  std::cout << "stage      median_us   p99_us   (" << out.summary.tracked_frames() << " frames of "
            << o.duration << " s gait, 36 markers, 10 % occlusion, 5 ghosts)\n";
  for (const auto& [name, t] : out.summary.timings())
    std::cout << "  " << name << std::string(10 - std::min<size_t>(9, name.size()), ' ')
              << t.median_us() << "\t" << t.p99_us() << "\n";
  return 0;
}

}  // namespace myolive::app
