// myolive: command-line entry point. The subcommands are the CLI contract of DESIGN.md.
#include <algorithm>
#include <exception>
#include <iostream>

#include "server/app/cli.h"

#include <cerrno>
#include <cstdlib>
#include "server/models/model_loader.h"
#include "server/models/osim_import.h"
#include "storage/database.h"
#include "formats/opensim_files.h"

namespace myolive::app {

Args::Args(const std::vector<std::string>& argv, const std::vector<std::string>& options,
           const std::vector<std::string>& flags) {
  auto in = [](const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  };
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.rfind("--", 0) != 0) {
      positional.push_back(a);
    } else if (in(flags, a)) {
      values[a] = "";
    } else if (in(options, a)) {
      if (i + 1 >= argv.size()) throw UsageError("option " + a + " needs a value");
      values[a] = argv[++i];
    } else {
      throw UsageError("unknown option " + a);
    }
  }
}

std::string Args::get(const std::string& name, const std::string& fallback) const {
  auto it = values.find(name);
  return it == values.end() ? fallback : it->second;
}

double Args::number(const std::string& name, double fallback, double min, double max) const {
  if (!has(name)) return fallback;
  const std::string v = get(name);
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !std::isfinite(x))
    throw UsageError(name + " expects a number, got '" + v + "'");
  if (x < min || x > max)
    throw UsageError(name + " takes " + std::to_string(min) + " to " + std::to_string(max) + ", got " + v);
  return x;
}

long long Args::integer(const std::string& name, long long fallback, long long min, long long max) const {
  if (!has(name)) return fallback;
  const std::string v = get(name);
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno == ERANGE) throw UsageError(name + " expects an integer, got '" + v + "'");
  if (x < min || x > max)
    throw UsageError(name + " takes " + std::to_string(min) + " to " + std::to_string(max) + ", got " + v);
  return x;
}

}  // namespace myolive::app

namespace {

constexpr const char* kUsage = R"(usage: myolive <command> [options]

commands:
  serve --demo [--port N] [--bind 127.0.0.1] [--web-root DIR] [--filter ekf-k|ekf-d [--ekf-d-lag FRAMES]]
                                             the server on a virtual-lab subject (loopback,
                                             no login): WebSocket /ws/live, REST /api/v1
  serve --config FILE | --demo --db FILE [--port N] [--bind ADDRESS]
                                             the same with users and login (see deploy/);
                                             with archive.postgres in the config, completed
                                             trials are pushed to that PostgreSQL archive
  serve --review --config FILE               a review server on the archive (archive.postgres):
                                             review pages, trials, exports; no capture source
  user add NAME --role admin|operator|reviewer --db FILE   (password on standard input)
  user list|remove NAME|token NAME [--days N] --db FILE
                                             users, roles and API tokens (--db: a SQLite
                                             file or the archive's PostgreSQL connection)
  export --db FILE --trial N [--what markers|kinematics|torques|grf|muscles|clinical|steps|cycles]
         [--format csv|trc|mot|sto|c3d] [--per-kg] --out FILE
                                             a recorded trial for OpenSim, Python, spreadsheets
  model info [FILE] [--protocol NAME|FILE]   JSON summary of a model file (default: the
                                             built-in full-body model) with a protocol
  synth --motion squat|gait|treadmill|jump|pendulum --duration S --seed N --out DIR
        [--mass KG] [--height M] [--protocol NAME|FILE] [--rate HZ] [--occlusion FRACTION]
        [--occlusion-burst S] [--occlusion-burst-at S] [--ghosts N] [--unlabeled] [--no-noise]
        [--camera-noise MM] [--skin-noise MM] [--plate-noise N] [--wand-offset MM] [--start S]
                                             virtual-lab take with known truth: markers.trc,
                                             forces.mot, forces_per_foot.mot, markers.c3d,
                                             truth.sto, truth_events.csv, subject.json, static.trc
                                             (labels.csv)
  id --kinematics FILE --forces FILE --out DIR [--subject FILE] [--forces-up y|z]
                                             inverse dynamics: torques.sto
  process --markers FILE.trc|.c3d [--forces FILE [--external-loads FILE.xml]] [--static FILE]
          [--mass KG|plates] [--protocol NAME|FILE] [--filter ekf-k|reference|ekf-d] [--unlabeled]
          [--ekf-d-lag FRAMES] [--subject FILE] [--moment-frame distal|proximal|global|jcs] [--up y|z]
          [--belt-velocity VX,VY[,VZ]] --out DIR
                                             the causal pipeline over a recording:
                                             kinematics.mot, torques.sto, grf.sto, clinical.sto,
                                             summary.json
  compare --ours DIR|clinical.sto --reference FILE.c3d|FILE.sto [--json] [--stance]
          [--mass KG] [--variables A,B] [--csv FILE]
                                             agreement (r, RMS, offset) of our clinical variables
                                             with a Plug-in Gait C3D's or an OpenSim result's
  import-osim FILE.osim --out FILE.json [--model FILE]
                                             muscle paths of an OpenSim model (Gait2392) mapped
                                             onto our skeleton (myolive.v1.MuscleSet)
  natnet-emulate --from FILE.c3d|.trc|.nndg [--version 2.5..4.4] [--rate HZ] [--loop]
                 [--multicast] [--command-port N] [--data-port N]
                                             a NatNet server on 127.0.0.1 streaming a recording
                                             or a capture (for clients without Motive)
  bench [--json] [--duration S]              per-stage timings (median, p99) on a standard
                                             virtual-lab take
  bench pendulum [--json] [--runs N] [--seed S] [--density per-step|eq22]
                 [--skin zero-phase|causal] [--speeds] [--lag N]
                                             the 2025 paper's Table 3 (EKF-D options on the
                                             double pendulum) or, --speeds, its Fig. 5
  bench body [--motion jump|gait] [--duration S] [--seed S] [--runs N] [--exact] [--all-feet]
             [--fk full|simplified] [--effort-noise accelerations|per-effort] [--sigma-a A]
             [--sigma-marker MM] [--no-priors] [--axial-prior S2] [--foot-roll-prior S2]
             [--no-contact] [--no-residual] [--sigma-contact MM] [--lag N]
             [--integrator I] [--phi P] [--density D]
                                             the full-body EKF-D against the truth and the
                                             EKF-K + inverse dynamics on virtual-lab takes
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace myolive;
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return args.empty() ? 2 : 0;
  }
  try {
    const std::string cmd = args[0];
    if (cmd == "model" && args.size() >= 2 && args[1] == "info")
      return app::RunModelInfo({args.begin() + 2, args.end()});
    if (cmd == "synth") return app::RunSynth({args.begin() + 1, args.end()});
    if (cmd == "id") return app::RunInverseDynamics({args.begin() + 1, args.end()});
    if (cmd == "process") return app::RunProcess({args.begin() + 1, args.end()});
    if (cmd == "compare") return app::RunCompare({args.begin() + 1, args.end()});
    if (cmd == "user") return app::RunUser({args.begin() + 1, args.end()});
    if (cmd == "export") return app::RunExport({args.begin() + 1, args.end()});
    if (cmd == "import-osim") return app::RunImportOsim({args.begin() + 1, args.end()});
    if (cmd == "bench") return app::RunBench({args.begin() + 1, args.end()});
    if (cmd == "serve") return app::RunServe({args.begin() + 1, args.end()});
    if (cmd == "natnet-emulate") return app::RunNatNetEmulate({args.begin() + 1, args.end()});
    throw app::UsageError("unknown command '" + cmd + "'");
  } catch (const app::UsageError& e) {
    std::cerr << "myolive: " << e.what() << "\n\n" << kUsage;
    return 2;
  } catch (const files::FormatError& e) {
    std::cerr << "myolive: file error: " << e.what() << "\n";
    return 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "myolive: " << e.what() << "\n";
    return 1;
  } catch (const storage::DatabaseError& e) {
    std::cerr << "myolive: database error: " << e.what() << "\n";
    return 1;
  } catch (const models::ImportError& e) {
    std::cerr << "myolive: import error: " << e.what() << "\n";
    return 1;
  } catch (const models::ModelError& e) {
    std::cerr << "myolive: model error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "myolive: error: " << e.what() << "\n";
    return 1;
  }
}
