#include "server/api/server.h"

#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>

#include "server/api/listener.h"
#include "server/api/shared_state.h"
#include "server/biomech/clinical.h"

namespace myolive::api {

namespace net = boost::asio;

// Calibrations the tracker made for the chosen subject go to the database (a worker, 4 Hz).
class CalibrationTimer {
 public:
  explicit CalibrationTimer(std::shared_ptr<SharedState> state) : state_(std::move(state)), timer_(state_->ioc) { Arm(); }
  void Cancel() {
    net::post(state_->ioc, [this] { timer_.cancel(); });
  }

 private:
  void Arm() {
    timer_.expires_after(std::chrono::milliseconds(250));
    timer_.async_wait([this](boost::system::error_code ec) {
      if (ec) return;
      state_->workers->TryPost([s = state_](storage::Database* db) { s->live.StoreNewCalibrations(*db); });
      Arm();
    });
  }
  std::shared_ptr<SharedState> state_;
  net::steady_timer timer_;
};

Server::Server(pipeline::Runtime* runtime, const ServerOptions& options)
    : state_(std::make_shared<SharedState>(runtime, options)) {
  if (!runtime && (!options.review_model || !options.db))
    throw std::invalid_argument("a review server needs a model and a database");
}

Server::~Server() { Stop(); }

uint16_t Server::Start() {
  const ServerOptions& o = state_->options;
  if (!o.tls_certificate.empty() || !o.tls_private_key.empty()) {
    auto ctx = std::make_unique<net::ssl::context>(net::ssl::context::tls_server);
    ctx->set_options(net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 |
                     net::ssl::context::no_sslv3 | net::ssl::context::no_tlsv1 | net::ssl::context::no_tlsv1_1);
    try {
      ctx->use_certificate_chain_file(o.tls_certificate);
      ctx->use_private_key_file(o.tls_private_key, net::ssl::context::pem);
    } catch (const boost::system::system_error& e) {
      throw std::runtime_error("TLS: cannot use certificate " + o.tls_certificate + " and key " + o.tls_private_key +
                               ": " + e.what());
    }
    state_->tls = std::move(ctx);
  }
  listener_ = std::make_shared<Listener>(state_, net::ip::tcp::endpoint(net::ip::make_address(o.bind), o.port));
  listener_->Run();
  state_->workers = std::make_unique<WorkerPool>(o.workers, o.max_waiting_requests, o.db);
  if (o.db) state_->reprocessor = std::make_unique<Reprocessor>(o.db->path(), state_->model());
  if (o.db && state_->runtime) calibrations_ = std::make_unique<CalibrationTimer>(state_);  // nothing to store without one
  for (int i = 0; i < std::max(1, o.threads); ++i)
    state_->threads.emplace_back([s = state_] {
      pipeline::RaiseToRealtime(10);  // below the pipeline: frames leave as soon as they exist
      s->ioc.run();
    });
  return listener_->port();
}

void Server::Stop() {
  if (state_->threads.empty()) return;
  listener_->Stop();
  if (calibrations_) calibrations_->Cancel();
  state_->ioc.stop();
  for (auto& t : state_->threads) t.join();
  state_->threads.clear();
  state_->workers.reset();  // after the network threads: no job is posted any more
}

v1::Status Server::status() const { return state_->Status(); }

void Server::Broadcast(std::shared_ptr<const std::string> message, std::chrono::steady_clock::time_point arrival) {
  state_->Broadcast(std::move(message), arrival);
}

storage::ExportNames ExportNamesOf(const biomech::Model& m) {
  storage::ExportNames n;
  n.coordinates = m.dof_names;
  n.efforts = biomech::EffortNames(m);
  for (const auto& mu : m.muscles) n.muscles.push_back(mu.name);
  for (const auto& mk : m.markers) n.markers.push_back(mk.name);
  for (const auto& p : m.force_plates) {
    const biomech::PlateFrame f = biomech::CalcPlateFrame(p);
    n.plates.push_back({p.corners, p.origin, f.center_W, f.R_WP});
  }
  for (int f : m.feet) n.feet.push_back(m.bodies[f].name);
  for (const biomech::ClinicalVariable& c : biomech::ClinicalVariables())
    n.clinical.push_back(c.id), n.clinical_units.push_back(c.unit);
  return n;
}

}  // namespace myolive::api
