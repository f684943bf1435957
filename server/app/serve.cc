// `myolive serve --demo [--port N] [--bind ADDRESS] [--web-root DIR] [--db FILE] [--filter ekf-k|ekf-d] [--ekf-d-lag FRAMES]` and
// `myolive serve --config FILE` (myolive.v1.ServerConfig JSON; deploy/myolive.example.json), and
// `myolive serve --review --config FILE`: a review server on the archive (archive.postgres), no
// capture source; several may serve one archive side by side (their sessions are in it).
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "drivers/natnet/client.h"
#include "drivers/plates/amti.h"
#include "drivers/replay/replay_source.h"
#include "drivers/virtual_lab/live_source.h"
#include "myolive/v1/server.pb.h"
#include "server/api/server.h"
#include "server/app/cli.h"
#include "server/models/model_loader.h"

namespace myolive::app {

namespace {
std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop = true; }

// Until SIGINT or SIGTERM.
void WaitForStop() {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::cerr << "serve: stopping\n";
}

bool Loopback(const std::string& bind) { return bind == "127.0.0.1" || bind == "::1"; }

v1::ServerConfig LoadConfig(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open the configuration");
  std::stringstream s;
  s << f.rdbuf();
  v1::ServerConfig c;
  google::protobuf::util::JsonParseOptions o;
  o.ignore_unknown_fields = false;
  const auto st = google::protobuf::util::JsonStringToMessage(s.str(), &c, o);
  if (!st.ok())
    throw std::runtime_error(path + ": not a valid configuration (myolive.v1.ServerConfig JSON): " +
                             std::string(st.message()));
  return c;
}
// The amplifier's plates from the config; their geometry replaces the model's plates.
std::vector<amti::PlateConfig> AmtiPlates(const v1::AmtiConfig& c) {
  if (c.plates_size() != 1 && c.plates_size() != 2)
    throw UsageError("amti.plates: an AMTI serial amplifier has 1 or 2 plates, the config gives " +
                     std::to_string(c.plates_size()));
  std::vector<amti::PlateConfig> out;
  for (int i = 0; i < c.plates_size(); ++i) {
    const v1::ServerPlate& p = c.plates(i);
    const std::string where = "amti.plates[" + std::to_string(i) + "]";
    if (p.corners_size() != 12 || p.origin_size() != 3 || p.calibration_size() != 72)
      throw UsageError(where + ": needs 12 corners values, 3 origin values and the 72 of the 6×12 calibration");
    amti::PlateConfig pc;
    pc.geometry.name = p.name().empty() ? "plate" + std::to_string(i + 1) : p.name();
    for (int k = 0; k < 4; ++k) pc.geometry.corners[k] = Eigen::Vector3d(p.corners(3 * k), p.corners(3 * k + 1), p.corners(3 * k + 2));
    pc.geometry.origin = Eigen::Vector3d(p.origin(0), p.origin(1), p.origin(2));
    for (int r = 0; r < 6; ++r)
      for (int k = 0; k < 12; ++k) pc.calibration(r, k) = p.calibration(12 * r + k);
    if (!pc.geometry.origin.allFinite() || !pc.calibration.allFinite())
      throw UsageError(where + ": values must be finite");
    out.push_back(pc);
  }
  return out;
}

}  // namespace

int RunServe(const std::vector<std::string>& argv) {
  const Args a(argv, {"--port", "--bind", "--config", "--db", "--web-root", "--filter", "--ekf-d-lag"},
               {"--demo", "--review"});
  if (!a.positional.empty()) throw UsageError("unexpected argument '" + a.positional[0] + "'");
  v1::ServerConfig cfg;
  if (a.has("--config")) cfg = LoadConfig(a.get("--config"));
  if (a.has("--demo")) cfg.set_demo(true);
  if (a.has("--db")) cfg.set_database(a.get("--db"));
  if (a.has("--bind")) cfg.set_bind(a.get("--bind"));
  if (a.has("--port")) cfg.set_port(static_cast<uint32_t>(a.integer("--port", 0, 0, 65535)));
  if (a.has("--web-root")) cfg.set_web_root(a.get("--web-root"));
  if (a.has("--filter")) cfg.set_filter(a.get("--filter"));
  pipeline::TrackerFilter filter;
  try {
    filter = pipeline::ParseTrackerFilter(cfg.filter().empty() ? "ekf-k" : cfg.filter());
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--filter / filter: ") + e.what());
  }
  if (cfg.bind().empty() || cfg.bind() == "localhost") cfg.set_bind("127.0.0.1");
  if (cfg.port() == 0 && !a.has("--port")) cfg.set_port(8080);
  if (cfg.port() > 65535) throw UsageError("port " + std::to_string(cfg.port()) + " is out of range");
  const int sources = cfg.demo() + cfg.has_natnet() + cfg.has_replay();
  const bool review = a.has("--review");
  if (review) {
    if (sources) throw UsageError("a review server (--review) has no camera source: remove demo, natnet and replay");
    if (cfg.has_amti()) throw UsageError("a review server (--review) reads no force plates: remove amti");
    if (!cfg.archive().postgres().empty()) cfg.set_database(cfg.archive().postgres());
    if (cfg.database().empty())
      throw UsageError("a review server needs its archive: archive.postgres (a PostgreSQL connection string) in --config");
  } else if (sources != 1)
    throw UsageError(sources == 0 ? "no camera source: use --demo, or give natnet or replay in --config"
                                  : "more than one camera source (demo, natnet, replay): choose one");
  if (cfg.database().empty() && !Loopback(cfg.bind()))
    throw UsageError("without --db there is no login, so only on the loopback address");
  if (cfg.tls().certificate().empty() != cfg.tls().private_key().empty())
    throw UsageError("tls needs both certificate and privateKey");

  api::ServerOptions so;
  so.port = static_cast<uint16_t>(cfg.port());
  so.bind = cfg.bind();
  so.session_hours = cfg.session_hours() > 0 ? cfg.session_hours() : 12;
  so.tls_certificate = cfg.tls().certificate();
  so.tls_private_key = cfg.tls().private_key();
  so.web_root = cfg.web_root().empty() ? MYOLIVE_WEB_DIST : cfg.web_root();
  if (!std::filesystem::is_regular_file(std::filesystem::path(so.web_root) / "index.html")) {
    std::cerr << "serve: no web client at " << so.web_root
              << " (build it with deploy/build.sh); serving a minimal page\n";
    so.web_root.clear();
  }
  std::unique_ptr<storage::Database> db;
  std::unique_ptr<storage::Recorder> recorder;
  std::unique_ptr<storage::Archiver> archiver;
  const bool pushes = !review && !cfg.archive().postgres().empty();  // a lab server with an archive
  if (pushes && cfg.database().empty())
    throw UsageError("archive: a lab server pushes its recorded trials from its database: give --db / database too");
  if (pushes && !storage::Database::IsPostgres(cfg.archive().postgres()))
    throw UsageError("archive.postgres: not a PostgreSQL connection string (postgresql://… or host=… dbname=…)");
  if (!cfg.database().empty()) {
    db = std::make_unique<storage::Database>(cfg.database());
    const std::string where = db->redacted();
    if (storage::ListUsers(*db).empty())
      std::cerr << "serve: " << where << " has no users yet: add one with "
                << "`myolive user add NAME --role admin --db '" << where << "'`\n";
    so.db = db.get();
    if (!review) {
      recorder = std::make_unique<storage::Recorder>(cfg.database());
      so.recorder = recorder.get();
    }
    if (pushes) {  // before the source: pushes start at once
      archiver = std::make_unique<storage::Archiver>(cfg.database(), cfg.archive().postgres());
      so.archiver = archiver.get();
      std::cerr << "serve: completed trials are pushed to the archive " << storage::Database::Redact(cfg.archive().postgres()) << "\n";
    }
  }
  const v1::ModelSpec spec =
      cfg.model().empty() ? models::DefaultModelSpec() : models::LoadModelSpecFile(cfg.model());
  biomech::Model reference = models::BuildModelWithProtocolArg(spec, cfg.protocol());
  if (review) {
    so.review_model = &reference;
    api::Server server(nullptr, so);
    const uint16_t port = server.Start();
    std::cerr << "serve: review server on " << db->redacted() << ", login required, on "
              << (so.tls_certificate.empty() ? "http" : "https") << "://" << so.bind << ":" << port
              << "/. Ctrl-C stops.\n";
    WaitForStop();
    server.Stop();
    return 0;
  }
  std::unique_ptr<pipeline::FrameSource> source;
  if (cfg.has_natnet()) {
    natnet::ClientOptions no;
    no.server = cfg.natnet().server().empty() ? "127.0.0.1" : cfg.natnet().server();
    if (cfg.natnet().command_port()) no.command_port = static_cast<uint16_t>(cfg.natnet().command_port());
    if (!cfg.natnet().local_interface().empty()) no.local = cfg.natnet().local_interface();
    no.up = cfg.natnet().z_up() ? files::UpAxis::kZ : files::UpAxis::kY;
    source = std::make_unique<natnet::NatNetSource>(no);
  } else if (cfg.has_replay()) {
    replay::ReplayOptions ro;
    ro.speed = cfg.replay().speed() > 0 ? cfg.replay().speed() : 1;
    ro.loop = cfg.replay().loop();
    source = replay::OpenReplay(cfg.replay().file(), ro, &reference, cfg.replay().forces());
  } else {
    std::cerr << "serve: generating the demo's virtual-lab takes…\n";
    // The EKF-D needs every foot measured (on a plate or in the air): its demo starts with the
    // squat and the jump on the plates; the gait crosses them once per pass.
    vlab::DemoMotions motions = vlab::DefaultDemoMotions();
    if (filter == pipeline::TrackerFilter::kEkfD) std::rotate(motions.begin(), motions.begin() + 1, motions.end());
    source = std::make_unique<vlab::LiveSource>(reference, 1, motions);
  }
  std::unique_ptr<amti::SerialPlates> amti_plates;
  if (cfg.has_amti()) {
    if (cfg.demo()) throw UsageError("the demo brings its own plates: amti needs natnet or replay");
    amti::SerialOptions ao;
    ao.port = cfg.amti().port();
    ao.rate = cfg.amti().rate() ? static_cast<int>(cfg.amti().rate()) : 100;
    const std::vector<amti::PlateConfig> plates = AmtiPlates(cfg.amti());
    std::cerr << "serve: AMTI amplifier on " << ao.port << ": stop, rate, auto-zero (up to "
              << ao.zero_timeout << " s), start…\n";
    amti_plates = std::make_unique<amti::SerialPlates>(ao, plates);
    reference.force_plates.clear();
    std::vector<plates::PlateRoute> routes;
    for (size_t i = 0; i < plates.size(); ++i) {
      reference.force_plates.push_back(biomech::FacingUp(plates[i].geometry));
      routes.push_back({amti_plates->buffer(), static_cast<int>(i)});
    }
    source = std::make_unique<plates::CombinedSource>(std::move(source), std::move(routes), cfg.camera_latency());
  }
  std::cerr << "serve: camera source: " << source->name() << "\n";
  pipeline::TrackerOptions to;
  to.subject_mass = cfg.subject_mass() > 0 ? cfg.subject_mass() : 70;
  to.filter = filter;
  to.ekf_d_lag = static_cast<int>(a.integer("--ekf-d-lag", to.ekf_d_lag, 0, 50));
  if (filter == pipeline::TrackerFilter::kEkfD && reference.force_plates.empty())
    throw UsageError("--filter ekf-d needs force plates (the model's, amti in --config, or the demo's)");
  pipeline::Runtime runtime(reference, to, std::move(source), cfg.demo());
  if (recorder)
    runtime.SetRecord([r = recorder.get()](const v1::RawFrame& raw, std::shared_ptr<const std::string> bytes) {
      r->Push(raw, std::move(bytes));
    });
  api::Server server(&runtime, so);
  const uint16_t port = server.Start();
  runtime.Start([&server](std::shared_ptr<const std::string> m, auto arrival) { server.Broadcast(std::move(m), arrival); });
  const char* scheme = so.tls_certificate.empty() ? "http" : "https";
  if (db)
    std::cerr << "serve: login required (users in " << cfg.database() << ") on " << scheme << "://"
              << so.bind << ":" << port << "/. Ctrl-C stops.\n";
  else
    std::cerr << "serve: no --db — serving WITHOUT login on " << scheme << "://" << so.bind << ":" << port
              << "/ (loopback only); live frames at " << (so.tls_certificate.empty() ? "ws" : "wss") << "://" << so.bind << ":" << port
              << "/ws/live. Ctrl-C stops.\n";
  WaitForStop();
  runtime.Stop();
  server.Stop();
  if (recorder && recorder->recording()) {
    recorder->Stop();
    std::cerr << "serve: the recording in progress was closed\n";
  }
  return 0;
}

}  // namespace myolive::app
