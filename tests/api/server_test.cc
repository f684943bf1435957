// The demo server on loopback with WebSocket clients written here (Beast): frames arrive at the
// camera rate, a client that never reads does not slow the others, bad input is rejected and
// the server keeps running.
#include "server/api/server.h"

#include "tests/api/demo_server.h"

#include <gtest/gtest.h>

#include "server/biomech/clinical.h"
#include "formats/c3d.h"

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <thread>

#include <google/protobuf/util/json_util.h>

#include "drivers/virtual_lab/live_source.h"
#include "storage/trials.h"
#include "tests/storage/temp_db.h"
#include "tests/biomech/test_util.h"
#include "tests/wait_until.h"

namespace myolive::api {
namespace {

using namespace testing_server;
using namespace std::chrono_literals;
using myolive::testing::WaitUntil;

TEST(Server, StreamsFramesAtTheCameraRateAndASlowClientDoesNotHurt) {
  DemoServer demo;
  Client fast(demo.port), slow(demo.port);  // `slow` never reads after its handshake
  const v1::ServerMessage hello = fast.Read();
  ASSERT_TRUE(hello.has_hello());
  EXPECT_EQ(hello.hello().model().bodies_size(), 18);
  EXPECT_EQ(hello.hello().model().marker_names_size(), 36);
  const v1::ModelDrawing& md = hello.hello().model();
  ASSERT_EQ(md.muscles_size(), 86);
  EXPECT_EQ(md.muscles(0).points_size(), 3 * md.muscles(0).point_bodies_size());
  ASSERT_EQ(md.coordinate_units_size(), 52);
  EXPECT_EQ(md.coordinate_units(0), "m");
  EXPECT_EQ(md.coordinate_units(3), "rad");
  EXPECT_EQ(md.effort_units(0), "N");
  EXPECT_EQ(md.effort_units(51), "N*m");
  EXPECT_GT(md.bodies(md.bodies_size() - 1).shape().radius() + md.bodies(1).shape().radii_size(), 0);
  // 30 s of frames (the issue's acceptance), content checked, muscles included.
  uint64_t first = 0, last = 0;
  int frames = 0, tracked = 0;
  std::optional<v1::ModelDrawing> scaled;  // the Hello sent again once the subject is scaled
  // Per step measured on the plates (the demo's walking part): the stance's peaks reach the
  // client this long after its foot off — in the stream's time (the frame that reports it) and
  // then from the frame's arrival at the pipeline to its receipt here.
  std::vector<double> step_detect_ms, step_transport_ms;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
    const v1::ServerMessage m = fast.Read();
    if (m.has_hello()) scaled = m.hello().model();
    if (!m.has_frame()) continue;
    for (const v1::GaitStride& g : m.frame().gait_strides())
      if (!g.complete() && g.kinetics_measured()) {
        step_detect_ms.push_back(1e3 * (m.frame().time() - g.foot_off()));
        const auto received = std::chrono::steady_clock::now().time_since_epoch();
        step_transport_ms.push_back(1e-6 * (std::chrono::duration_cast<std::chrono::nanoseconds>(received).count() -
                                            static_cast<double>(m.frame().arrival_steady_ns())));
        EXPECT_TRUE(std::isfinite(g.kam_first())) << g.foot_off();
      }
    if (frames == 0) first = m.frame().number();
    last = m.frame().number();
    ++frames;
    tracked += m.frame().state() == v1::TRACKING;
    if (m.frame().state() == v1::TRACKING) {
      ASSERT_EQ(m.frame().body_positions_size(), 3 * 18);
      ASSERT_EQ(m.frame().coordinates_size(), 52);
      ASSERT_EQ(m.frame().efforts_size(), 52);
      ASSERT_EQ(m.frame().muscle_activations_size(), 86);
      ASSERT_EQ(m.frame().muscle_point_counts_size(), 86);
      ASSERT_EQ(m.frame().joint_reactions_size(), 6);
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  printf("fast client: %d frames in %.2f s (%.1f Hz), numbers %llu–%llu, %d tracked\n", frames,
         seconds, frames / seconds, (unsigned long long)first, (unsigned long long)last, tracked);
  for (size_t i = 0; i < step_detect_ms.size(); ++i)
    printf("step on the plates: its peaks reported %.1f ms after its foot off, received %.2f ms after that frame's "
           "arrival\n", step_detect_ms[i], step_transport_ms[i]);
  EXPECT_GE(step_detect_ms.size(), 2u);  // the walking part's steps on the two plates
  for (double ms : step_detect_ms) EXPECT_LE(ms, 30);  // the frame after the load falls below 10 N
  EXPECT_GE(frames, 0.99 * (last - first + 1));  // none missing for the reading client
  ASSERT_TRUE(scaled) << "no Hello with the scaled model";
  const int thigh = 6;  // a body with a joint offset that scaling changes
  ASSERT_EQ(scaled->bodies_size(), 18);
  const biomech::Model& ref = testing::DefaultModel();  // the first Hello may be the scaled one already
  EXPECT_NE(scaled->bodies(thigh).joint(2), static_cast<float>(ref.bodies[thigh].p_PJ_ref.z())) << ref.bodies[thigh].name;
  double ref_mass = 0;
  for (const auto& b : ref.bodies) ref_mass += b.mass;
  EXPECT_NEAR(scaled->body_mass(), 70.0, 1e-9);  // the subject's mass, not the reference's
  EXPECT_GT(std::abs(ref_mass - 70.0), 1.0);
  EXPECT_GE(frames / seconds, 95.0);
  EXPECT_GT(tracked, frames / 2);
  int status = 0;
  const std::string s = Get(demo.port, "/api/v1/status", http::verb::get, "", &status);
  EXPECT_EQ(status, 200);
  // The slow client stalled for longer than the 5 s limit and was disconnected.
  EXPECT_NE(s.find("\"clients\":1"), std::string::npos) << s;
  EXPECT_NE(s.find("\"framesDropped\":\"0\""), std::string::npos) << s;  // the pipeline kept up
}

// A client that never reads is disconnected once its socket has taken nothing for the stall
// limit (here 1 s; 5 s by default), after its socket buffers have filled.
TEST(Server, DropsAClientThatNeverReads) {
  pipeline::TrackerOptions o;
  pipeline::Runtime runtime(testing::DefaultModel(), o,
                            std::make_unique<vlab::LiveSource>(testing::DefaultModel()), true);
  ServerOptions so;
  so.port = 0;
  so.write_stall_limit = std::chrono::milliseconds(1000);
  so.socket_send_buffer = 16 * 1024;  // fill quickly
  Server server(&runtime, so);
  const uint16_t port = server.Start();
  runtime.Start([&server](std::shared_ptr<const std::string> m, auto arrival) { server.Broadcast(std::move(m), arrival); });
  Client slow(port);
  slow.ws.next_layer().set_option(net::socket_base::receive_buffer_size(4096));
  int status = 0;
  std::string s;
  const bool dropped = WaitUntil(
      [&] {
        s = Get(port, "/api/v1/status", http::verb::get, "", &status);
        return s.find("\"clients\":0") != std::string::npos;
      },
      30s, 100ms);
  EXPECT_TRUE(dropped) << s;
  runtime.Stop();
  server.Stop();
}

TEST(Server, RejectsBadInputAndKeepsRunning) {
  DemoServer demo;
  int status = 0;
  Get(demo.port, "/../etc/passwd", http::verb::get, "", &status);
  EXPECT_EQ(status, 400);
  Get(demo.port, "/nope", http::verb::get, "", &status);
  EXPECT_EQ(status, 404);
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{not json", &status);
  EXPECT_EQ(status, 400);
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"reinitialize\":{}}", &status);
  EXPECT_EQ(status, 200);
  {  // Garbage on the WebSocket: the server closes that connection.
    Client c(demo.port);
    c.Read();  // hello
    c.ws.text(true);
    c.ws.write(net::buffer(std::string("hello?")));
    beast::error_code ec;
    beast::flat_buffer b;
    for (int i = 0; i < 1000 && !ec; ++i) c.ws.read(b, ec), b.consume(b.size());
    EXPECT_EQ(ec, websocket::error::closed);
  }
  {  // Oversized message (beyond read_message_max).
    Client c(demo.port);
    c.Read();
    c.ws.binary(true);
    beast::error_code ec;
    c.ws.write(net::buffer(std::string(200000, 'x')), ec);
    beast::flat_buffer b;
    for (int i = 0; i < 1000 && !ec; ++i) c.ws.read(b, ec), b.consume(b.size());
    EXPECT_TRUE(ec);
  }
  // Malformed HTTP.
  {
    net::io_context ioc;
    tcp::socket s(ioc);
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), demo.port));
    net::write(s, net::buffer(std::string("NOT HTTP AT ALL\r\n\r\n")));
    char buf[256];
    beast::error_code ec;
    const size_t n = s.read_some(net::buffer(buf), ec);
    EXPECT_NE(std::string(buf, n).find("400"), std::string::npos);
  }
  Get(demo.port, "/api/v1/status", http::verb::get, "", &status);
  EXPECT_EQ(status, 200);  // still running
}

TEST(Server, ASubscribeRateLimitThinsTheFramesOfThatClientOnly) {
  DemoServer demo;
  Client slow(demo.port), full(demo.port);
  ASSERT_TRUE(slow.Read().has_hello());
  ASSERT_TRUE(full.Read().has_hello());
  v1::ClientMessage m;
  m.mutable_subscribe()->set_max_rate_hz(10);
  slow.ws.binary(true);
  slow.ws.write(net::buffer(m.SerializeAsString()));
  // The limit applies once the server has read the subscribe: frames then come ≥ 60 ms apart.
  auto last = std::chrono::steady_clock::now();
  ASSERT_TRUE(WaitUntil(
      [&] {
        if (!slow.Read().has_frame()) return false;
        const auto now = std::chrono::steady_clock::now();
        const bool apart = now - last > 60ms;
        last = now;
        return apart;
      },
      10s, 0ms));
  auto count = [](Client& c, double seconds) {
    int frames = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) frames += c.Read().has_frame();
    return frames;
  };
  std::thread t([&] { count(full, 2.7); });
  count(slow, 0.5);  // what was sent before the limit applied
  const int n = count(slow, 2.0);
  t.join();
  std::cout << n << " frames in 2 s at max_rate_hz 10\n";
  EXPECT_GE(n, 15);  // 10 Hz over 2 s, with scheduling jitter either way
  EXPECT_LE(n, 22);
}

TEST(Server, ServesHttpsAndWssWithACertificateAndRefusesPlainText) {
  const std::string dir = ::testing::TempDir();
  const std::string cert = dir + "/myolive_cert.pem", key = dir + "/myolive_key.pem";
  ASSERT_EQ(std::system(("openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost -keyout " +
                         key + " -out " + cert + " 2>/dev/null").c_str()), 0);
  pipeline::TrackerOptions o;
  pipeline::Runtime runtime(testing::DefaultModel(), o, std::make_unique<vlab::LiveSource>(testing::DefaultModel()), true);
  ServerOptions so;
  so.port = 0;
  so.tls_certificate = cert, so.tls_private_key = key;
  Server server(&runtime, so);
  const uint16_t port = server.Start();
  runtime.Start([&server](std::shared_ptr<const std::string> m, auto arrival) { server.Broadcast(std::move(m), arrival); });
  net::ssl::context ctx(net::ssl::context::tls_client);
  ctx.set_verify_mode(net::ssl::verify_none);  // self-signed for the test
  net::io_context ioc;
  {  // HTTPS
    beast::ssl_stream<beast::tcp_stream> s(ioc, ctx);
    beast::get_lowest_layer(s).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    s.handshake(net::ssl::stream_base::client);
    http::request<http::string_body> req{http::verb::get, "/api/v1/status", 11};
    req.set(http::field::host, "127.0.0.1");
    http::write(s, req);
    beast::flat_buffer b;
    http::response<http::string_body> res;
    http::read(s, b, res);
    EXPECT_EQ(res.result_int(), 200);
    EXPECT_NE(res.body().find("serverVersion"), std::string::npos);
  }
  {  // WSS: the hello and frames
    websocket::stream<beast::ssl_stream<tcp::socket>> ws(ioc, ctx);
    beast::get_lowest_layer(ws).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    ws.next_layer().handshake(net::ssl::stream_base::client);
    ws.handshake("127.0.0.1:" + std::to_string(port), "/ws/live");
    beast::flat_buffer b;
    ws.read(b);
    v1::ServerMessage m;
    ASSERT_TRUE(m.ParseFromArray(b.data().data(), static_cast<int>(b.size())));
    EXPECT_TRUE(m.has_hello());
    for (int i = 0; i < 50 && !m.has_frame(); ++i) {  // status and events may come first
      b.consume(b.size());
      ws.read(b);
      ASSERT_TRUE(m.ParseFromArray(b.data().data(), static_cast<int>(b.size())));
    }
    EXPECT_TRUE(m.has_frame());
  }
  {  // Plain HTTP to the TLS port: no answer but a closed connection.
    tcp::socket s(ioc);
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    net::write(s, net::buffer(std::string("GET /api/v1/status HTTP/1.1\r\nHost: x\r\n\r\n")));
    char buf[512];
    beast::error_code ec;
    size_t n = 0, total = 0;
    while (!ec) n = s.read_some(net::buffer(buf), ec), total += n;
    EXPECT_EQ(std::string(buf, std::min(n, size_t(12))).find("HTTP/1.1 200"), std::string::npos);
  }
  runtime.Stop();
  server.Stop();
  so.tls_private_key = dir + "/nope.pem";
  Server bad(&runtime, so);
  EXPECT_THROW(bad.Start(), std::runtime_error);
}

TEST(Server, LoginRolesAndTokensGuardTheApiAndTheWebSocket) {
  const std::string file = testing::TempDb("myolive_auth.db");
  storage::Database db(file);
  storage::AddUser(db, "olga", storage::Role::kOperator, "operator-password");
  const storage::User rita = storage::AddUser(db, "rita", storage::Role::kReviewer, "reviewer-password");
  DemoServer demo(&db);
  int status = 0;
  // Unauthenticated: 401 on the API and on the WebSocket upgrade; the page itself is public.
  Get(demo.port, "/api/v1/status", http::verb::get, "", &status);
  EXPECT_EQ(status, 401);
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"reinitialize\":{}}", &status);
  EXPECT_EQ(status, 401);
  Get(demo.port, "/", http::verb::get, "", &status);
  EXPECT_EQ(status, 200);
  EXPECT_THROW(Client c(demo.port), boost::system::system_error);
  // Wrong password: 401, audited.
  Get(demo.port, "/api/v1/login", http::verb::post, "{\"name\":\"rita\",\"password\":\"wrong-one\"}", &status);
  EXPECT_EQ(status, 401);
  // The reviewer logs in: reads, but a command is 403 (REST) or a "forbidden" event (WebSocket).
  std::string cookie;
  const std::string who = Get(demo.port, "/api/v1/login", http::verb::post,
                              "{\"name\":\"rita\",\"password\":\"reviewer-password\"}", &status, {}, &cookie);
  ASSERT_EQ(status, 200) << who;
  EXPECT_NE(who.find("\"reviewer\""), std::string::npos);
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos);
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos);
  const std::string session = cookie.substr(0, cookie.find(';'));
  Get(demo.port, "/api/v1/status", http::verb::get, "", &status, {{http::field::cookie, session}});
  EXPECT_EQ(status, 200);
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"reinitialize\":{}}", &status,
      {{http::field::cookie, session}});
  EXPECT_EQ(status, 403);
  {
    Client c(demo.port, session, "http://127.0.0.1:" + std::to_string(demo.port));
    ASSERT_TRUE(c.Read().has_hello());
    v1::ClientMessage m;
    m.mutable_command()->mutable_reinitialize();
    c.ws.binary(true);
    c.ws.write(net::buffer(m.SerializeAsString()));
    bool forbidden = false;
    for (int i = 0; i < 300 && !forbidden; ++i) {
      const v1::ServerMessage r = c.Read();
      forbidden = r.has_event() && r.event().kind() == "forbidden";
    }
    EXPECT_TRUE(forbidden);
  }
  // A page from another origin may not open the WebSocket, even with the cookie.
  EXPECT_THROW(Client c(demo.port, session, "http://evil.example"), boost::system::system_error);
  // An operator's API token: commands allowed. A revoked or made-up token: 401.
  const storage::User olga = *storage::CheckPassword(db, "olga", "operator-password");
  const std::string token = storage::IssueToken(db, olga, storage::TokenKind::kApi, 3600);
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"reinitialize\":{}}", &status,
      {{http::field::authorization, "Bearer " + token}});
  EXPECT_EQ(status, 200);
  storage::RevokeToken(db, token);
  Get(demo.port, "/api/v1/status", http::verb::get, "", &status, {{http::field::authorization, "Bearer " + token}});
  EXPECT_EQ(status, 401);
  Get(demo.port, "/api/v1/status", http::verb::get, "", &status,
      {{http::field::authorization, "Bearer " + std::string(64, 'a')}});
  EXPECT_EQ(status, 401);
  // An expired session is no session.
  const std::string old = storage::IssueToken(db, rita, storage::TokenKind::kSession, -1);
  Get(demo.port, "/api/v1/status", http::verb::get, "", &status, {{http::field::cookie, "myolive_session=" + old}});
  EXPECT_EQ(status, 401);
  // Logout revokes the session.
  Get(demo.port, "/api/v1/logout", http::verb::post, "", &status, {{http::field::cookie, session}});
  EXPECT_EQ(status, 200);
  Get(demo.port, "/api/v1/status", http::verb::get, "", &status, {{http::field::cookie, session}});
  EXPECT_EQ(status, 401);
  // Everything is in the audit log.
  storage::Statement a = db.Prepare("SELECT group_concat(user || ':' || action, ' ') FROM audit_log");
  ASSERT_TRUE(a.Step());
  EXPECT_EQ(a.Text(0), "rita:login_failed rita:login rita:logout");
}

// A demo server with a database and a recorder, an operator "olga" and a reviewer "rita" with
// API tokens ("Bearer …" in op and rev).
struct StoreServer {
  std::string file;
  storage::Database db;
  storage::Recorder recorder;
  storage::User olga, rita;
  std::string op, rev;
  DemoServer demo;
  explicit StoreServer(const std::string& name)
      : file(testing::TempDb(name)), db(file), recorder(file),
        olga(storage::AddUser(db, "olga", storage::Role::kOperator, "operator-password")),
        rita(storage::AddUser(db, "rita", storage::Role::kReviewer, "reviewer-password")),
        op("Bearer " + storage::IssueToken(db, olga, storage::TokenKind::kApi, 600)),
        rev("Bearer " + storage::IssueToken(db, rita, storage::TokenKind::kApi, 600)),
        demo(&db, &recorder) {}
};

std::vector<std::pair<http::field, std::string>> AsUser(const std::string& bearer) {
  return {{http::field::authorization, bearer}};
}

TEST(Server, ASubjectIsScaledOnceThenItsStoredCalibrationIsUsedUntilRecalibrated) {
  StoreServer server("myolive_subjects.db");
  storage::Database& db = server.db;
  DemoServer& demo = server.demo;
  const std::string &op = server.op, &rev = server.rev;
  int status = 0;
  const auto as = AsUser;
  auto command = [&](const std::string& json, const std::string& who) {
    return Get(demo.port, "/api/v1/live/commands", http::verb::post, json, &status, as(who));
  };
  auto wait_for = [&](int calibrations) {
    WaitUntil([&] { return storage::CountCalibrations(db, "S07") >= calibrations; }, 10s);
    return storage::CountCalibrations(db, "S07");
  };
  Get(demo.port, "/api/v1/subjects", http::verb::post, "{\"code\":\"S07\",\"mass\":68.5,\"height\":1.74}", &status, as(rev));
  EXPECT_EQ(status, 403);
  Get(demo.port, "/api/v1/subjects", http::verb::post, "{\"code\":\"S07\",\"mass\":68.5,\"height\":1.74}", &status, as(op));
  ASSERT_EQ(status, 200);
  Get(demo.port, "/api/v1/subjects", http::verb::post, "{\"code\":\"S07\"}", &status, as(op));
  EXPECT_EQ(status, 409);  // exists
  command("{\"chooseSubject\":{\"code\":\"nobody\"}}", op);
  EXPECT_EQ(status, 404);
  // First choice: no calibration yet, so the tracker scales and the result is stored.
  EXPECT_NE(command("{\"chooseSubject\":{\"code\":\"S07\"}}", op).find("to be scaled"), std::string::npos);
  ASSERT_EQ(wait_for(1), 1);
  const auto cal = storage::LatestCalibration(db, "S07");
  ASSERT_TRUE(cal);
  EXPECT_EQ(cal->scale_factors_size(), 17);
  EXPECT_EQ(cal->marker_offsets_size(), 3 * 36);
  EXPECT_DOUBLE_EQ(cal->mass(), 68.5);
  // Chosen again: the stored calibration is used (only the pose is labeled), nothing new stored.
  EXPECT_NE(command("{\"chooseSubject\":{\"code\":\"S07\"}}", op).find("stored"), std::string::npos);
  std::string st;
  WaitUntil(
      [&] {
        st = Get(demo.port, "/api/v1/status", http::verb::get, "", &status, as(rev));
        return st.find("\"subject\":\"S07\"") != std::string::npos &&
               st.find("\"calibrationFromStore\":true") != std::string::npos;
      },
      10s, 50ms);
  EXPECT_NE(st.find("\"subject\":\"S07\""), std::string::npos) << st;
  EXPECT_NE(st.find("\"calibrationFromStore\":true"), std::string::npos) << st;
  EXPECT_EQ(storage::CountCalibrations(db, "S07"), 1);
  // Recalibration is explicit: a reviewer may not, an operator may; a second calibration appears.
  command("{\"recalibrate\":{}}", rev);
  EXPECT_EQ(status, 403);
  command("{\"recalibrate\":{}}", op);
  ASSERT_EQ(status, 200);
  EXPECT_EQ(wait_for(2), 2);
}

TEST(Server, ReprocessingATrialRerunsItsRawFramesIntoANewTrialWithProgress) {
  StoreServer server("myolive_reprocess.db");
  storage::Database& db = server.db;
  DemoServer& demo = server.demo;
  const std::string &op = server.op, &rev = server.rev;
  int status = 0;
  const auto as = AsUser;
  ASSERT_TRUE(WaitUntil([&] { return StatusOf(demo.port, as(op)).state() == v1::TRACKING; },
                        20s, 50ms));  // tracking before the recording
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"startRecording\":{\"trialName\":\"walk\"}}", &status, as(op));
  ASSERT_EQ(status, 200);
  ASSERT_TRUE(WaitUntil([&] { return StatusOf(demo.port, as(op)).recorded_frames() >= 200; }, 20s, 50ms));  // 2 s at 100 Hz
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"stopRecording\":{}}", &status, as(op));
  const v1::TrialRecord source = storage::ListTrials(db, {}).trials(0);
  const std::string url = "/api/v1/trials/" + std::to_string(source.id()) + "/reprocess";
  Get(demo.port, url, http::verb::post, "{}", &status, as(rev));
  EXPECT_EQ(status, 403);
  Get(demo.port, url, http::verb::post, "{\"filter\":\"ekf-x\"}", &status, as(op));
  EXPECT_EQ(status, 400);
  // Starts a reprocessing with `filter` and waits (up to 20 s) until it is no longer processing.
  auto reprocess = [&](const std::string& filter, int64_t* target) {
    const std::string answer = Get(demo.port, url, http::verb::post, "{\"filter\":\"" + filter + "\"}", &status, as(op));
    EXPECT_EQ(status, 200) << answer;
    *target = std::stoll(answer.substr(answer.find(':') + 2));
    std::optional<v1::TrialRecord> t;
    WaitUntil(
        [&] {
          t = storage::GetTrial(db, *target);
          return t && t->state() != "processing";
        },
        20s, 50ms);
    return t;
  };
  int64_t target = 0;
  std::optional<v1::TrialRecord> t = reprocess("ekf-k", &target);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->state(), "done");
  EXPECT_EQ(t->source_trial(), source.id());
  EXPECT_EQ(t->frames(), source.frames());
  EXPECT_NE(t->name().find("reprocessed"), std::string::npos);
  // The same causal pipeline on the same raw frames: after its own start-up (labeling and
  // scaling at the first frames) it tracks like the live run.
  const auto live = storage::ReadResultFrames(db, source.id(), -1e300, 1e300);
  const auto again = storage::ReadResultFrames(db, target, -1e300, 1e300);
  ASSERT_EQ(live.size(), again.size());
  int tracked = 0;
  double worst = 0;
  for (size_t i = 0; i < again.size(); ++i) {
    tracked += again[i].state() == v1::TRACKING;
    if (i + 50 >= again.size() && again[i].coordinates_size() == 52 && live[i].coordinates_size() == 52)
      for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(double(again[i].coordinates(j)) - live[i].coordinates(j)));
  }
  EXPECT_GT(tracked, 0.8 * again.size());
  EXPECT_LT(worst, 0.02) << "pelvis position, last 50 frames, reprocessed vs live (m)";
  // Its frames read like any trial's (raw points from the source trial).
  const std::string frames = Get(demo.port, "/api/v1/trials/" + std::to_string(target) + "/frames?format=protobuf&limit=5",
                                 http::verb::get, "", &status, as(rev));
  v1::FrameList fl;
  ASSERT_TRUE(fl.ParseFromString(frames));
  ASSERT_EQ(fl.frames_size(), 5);
  EXPECT_GT(fl.frames(4).points_size(), 0);
  // Again with the EKF-D stage.
  int64_t target_d = 0;
  t = reprocess("ekf-d", &target_d);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->state(), "done");
  EXPECT_EQ(t->filter(), "ekf-d");
  // The demo's first motion is the gait, which walks off the plates: the EKF-K's estimate stands
  // there (the EKF-D needs every foot measured; see Server.TheEkfDFilterGivesTheLiveEstimate).
  const auto dynamic = storage::ReadResultFrames(db, target_d, -1e300, 1e300);
  ASSERT_EQ(dynamic.size(), live.size());
  int tracked_d = 0;
  for (const v1::Frame& f : dynamic) tracked_d += f.state() == v1::TRACKING;
  EXPECT_GT(tracked_d, 0.8 * dynamic.size());
}

// serve --filter ekf-d on the demo's jump (both feet on the plates): the live frames carry the
// EKF-D's estimate 0.2 s into the tracking, with its stage time; the status names the filter.
TEST(Server, TheEkfDFilterGivesTheLiveEstimate) {
  DemoServer demo(nullptr, nullptr, pipeline::TrackerFilter::kEkfD);
  Client c(demo.port);
  int frames = 0, tracked = 0, by_ekf_d = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(4)) {
    const v1::ServerMessage m = c.Read();
    if (!m.has_frame()) continue;
    ++frames;
    tracked += m.frame().state() == v1::TRACKING;
    if (m.frame().quality().ekf_d()) {
      ++by_ekf_d;
      EXPECT_GT(m.frame().timings().ekf_d_us(), 0);
      EXPECT_EQ(m.frame().efforts_size(), 52);
    }
  }
  std::printf("live EKF-D: %d frames, %d tracked, %d estimated by the EKF-D\n", frames, tracked, by_ekf_d);
  EXPECT_GT(by_ekf_d, 0.7 * tracked);
  int status = 0;
  const std::string st = Get(demo.port, "/api/v1/status", http::verb::get, "", &status);
  EXPECT_EQ(status, 200);
  EXPECT_NE(st.find("\"filter\":\"ekf-d\""), std::string::npos) << st;
}

TEST(Server, OperatorsRecordReviewersReviewAndExportAndInjectionIsData) {
  StoreServer server("myolive_review.db");
  storage::Database& db = server.db;
  DemoServer& demo = server.demo;
  const std::string &op = server.op, &rev = server.rev;
  int status = 0;
  const auto as = AsUser;
  // The reviewer may not record; the operator records 1.5 s.
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"startRecording\":{\"trialName\":\"walk\"}}", &status, as(rev));
  EXPECT_EQ(status, 403);
  const std::string started = Get(demo.port, "/api/v1/live/commands", http::verb::post,
                                  "{\"startRecording\":{\"trialName\":\"walk\"}}", &status, as(op));
  ASSERT_EQ(status, 200) << started;
  ASSERT_TRUE(WaitUntil([&] { return StatusOf(demo.port, as(rev)).recorded_frames() >= 150; }, 20s, 50ms));  // 1.5 s at 100 Hz
  const std::string st = Get(demo.port, "/api/v1/status", http::verb::get, "", &status, as(rev));
  EXPECT_NE(st.find("\"recording\":true"), std::string::npos) << st;
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"stopRecording\":{}}", &status, as(op));
  ASSERT_EQ(status, 200);
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"stopRecording\":{}}", &status, as(op));
  EXPECT_EQ(status, 409);  // not recording
  // The reviewer lists, reads and exports.
  const std::string trials = Get(demo.port, "/api/v1/trials?name=wal", http::verb::get, "", &status, as(rev));
  ASSERT_EQ(status, 200);
  v1::TrialList list;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(trials, &list).ok()) << trials;
  ASSERT_EQ(list.trials_size(), 1);
  const v1::TrialRecord& t = list.trials(0);
  EXPECT_GE(t.frames(), 130u);  // 1.5 s at 100 Hz, minus start-up
  EXPECT_LE(t.frames(), 170u);
  const std::string frames = Get(demo.port, "/api/v1/trials/" + std::to_string(t.id()) + "/frames?format=protobuf&from=" +
                                     std::to_string(t.started()) + "&to=" + std::to_string(t.started() + 0.5),
                                 http::verb::get, "", &status, as(rev));
  ASSERT_EQ(status, 200);
  v1::FrameList fl;
  ASSERT_TRUE(fl.ParseFromString(frames));
  ASSERT_GE(fl.frames_size(), 45);
  EXPECT_EQ(fl.frames(10).body_positions_size(), 54);  // recomputed from the coordinates
  EXPECT_EQ(fl.frames(10).muscle_point_counts_size(), 86);
  EXPECT_EQ(fl.frames(10).points_size() / 3, fl.frames(10).point_labels_size());
  const std::string sto = Get(demo.port, "/api/v1/trials/" + std::to_string(t.id()) + "/export?what=torques&format=sto",
                              http::verb::get, "", &status, as(rev));
  ASSERT_EQ(status, 200);
  EXPECT_NE(sto.find("knee_r_y"), std::string::npos);
  // Injection attempts in every parameter: answered, bound, harmless.
  for (const std::string& q : std::vector<std::string>{"/api/v1/trials?name=%27%3B%20DROP%20TABLE%20trials%3B--",
                              "/api/v1/trials?subject=%27%20OR%20%271%27%3D%271",
                              "/api/v1/subjects?code=%25%27%20OR%201%3D1%20--",
                              "/api/v1/sessions?subject=x%27%3BDELETE%20FROM%20users%3B--",
                              "/api/v1/trials?session=1%20OR%201%3D1",
                              "/api/v1/trials/1%20OR%201%3D1",
                              "/api/v1/trials/" + std::to_string(t.id()) + "/export?what=torques%27--&format=sto"}) {
    const std::string body = Get(demo.port, q, http::verb::get, "", &status, as(rev));
    EXPECT_TRUE(status == 200 || status == 400 || status == 404) << q << ": " << status;
    EXPECT_EQ(body.find("\"trials\":[{"), std::string::npos) << q << " leaked: " << body;
  }
  storage::Statement c = db.Prepare("SELECT (SELECT count(*) FROM trials), (SELECT count(*) FROM users)");
  ASSERT_TRUE(c.Step());
  EXPECT_EQ(c.Int(0), 1);
  EXPECT_EQ(c.Int(1), 2);
  c.Reset();
  // The whole take as C3D, read back by our reader.
  const std::string c3d = Get(demo.port, "/api/v1/trials/" + std::to_string(t.id()) + "/export?format=c3d",
                              http::verb::get, "", &status, as(rev));
  ASSERT_EQ(status, 200);
  const files::C3dFile cf = files::ReadC3d(c3d, "export.c3d");
  EXPECT_EQ(static_cast<uint64_t>(cf.num_frames()), t.frames());
  EXPECT_EQ(cf.num_points(), 36 + 22);  // the markers, then Plug-in Gait's 11 outputs per side
  EXPECT_EQ(cf.plates.size(), 2u);
  // The clinical variables as Plug-in Gait points: equal to the trial's within float precision,
  // moments in N·mm/kg, the units in the POINT parameters as Vicon writes them.
  const int knee = cf.Point("RKneeAngles"), moment = cf.Point("LKneeMoment"), power = cf.Point("RAnklePower");
  ASSERT_GE(knee, 36);
  ASSERT_GE(moment, 36);
  ASSERT_GE(power, 36);
  const std::vector<v1::Frame> stored = storage::ReadResultFrames(db, t.id(), -1e300, 1e300);
  ASSERT_EQ(static_cast<int>(stored.size()), cf.num_frames());
  int compared = 0;
  for (size_t i = 0; i < stored.size(); ++i) {
    if (stored[i].clinical_size() != biomech::kClinicalCount) {
      EXPECT_TRUE(std::isnan(cf.points(i, 3 * knee))) << i;
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(cf.points(i, 3 * knee + a), stored[i].clinical(biomech::kKneeAngles + a)) << i;
      EXPECT_FLOAT_EQ(cf.points(i, 3 * moment + a), 1e3 * stored[i].clinical(biomech::kClinicalPerSide + biomech::kKneeMoment + a));
    }
    EXPECT_EQ(cf.points(i, 3 * power + 2), stored[i].clinical(biomech::kAnklePower));
    ++compared;
  }
  EXPECT_GT(compared, 100);
  for (const auto& [name, unit] : std::vector<std::pair<std::string, std::string>>{
           {"ANGLE_UNITS", "deg"}, {"MOMENT_UNITS", "Nmm/kg"}, {"POWER_UNITS", "W/kg"}}) {
    const files::C3dParameter* p = cf.Find("POINT", name);
    ASSERT_TRUE(p && !p->strings.empty()) << name;
    EXPECT_EQ(p->strings[0], unit);
  }
  const files::C3dParameter* angles = cf.Find("POINT", "ANGLES");
  ASSERT_TRUE(angles);
  EXPECT_NE(std::find(angles->strings.begin(), angles->strings.end(), "RKneeAngles"), angles->strings.end());
  // And as a table with the library's column names.
  const std::string csv = Get(demo.port, "/api/v1/trials/" + std::to_string(t.id()) + "/export?what=clinical&format=csv",
                              http::verb::get, "", &status, as(rev));
  ASSERT_EQ(status, 200);
  EXPECT_NE(csv.find("time_s,RPelvisAngles_X,RPelvisAngles_Y"), std::string::npos);
  EXPECT_NE(csv.find(",LAnklePower_Z\n"), std::string::npos);
  // A reviewer may not delete; an operator may, and the trial's frames go with it.
  const std::string trial_path = "/api/v1/trials/" + std::to_string(t.id());
  Get(demo.port, trial_path, http::verb::delete_, "", &status, as(rev));
  EXPECT_EQ(status, 403);
  Get(demo.port, trial_path, http::verb::delete_, "", &status, as(op));
  EXPECT_EQ(status, 200);
  Get(demo.port, trial_path, http::verb::delete_, "", &status, as(op));
  EXPECT_EQ(status, 404);
  storage::Statement gone = db.Prepare("SELECT (SELECT count(*) FROM trials), (SELECT count(*) FROM raw_frames), (SELECT count(*) FROM result_frames)");
  ASSERT_TRUE(gone.Step());
  EXPECT_EQ(gone.Int(0), 0);
  EXPECT_EQ(gone.Int(1), 0);
  EXPECT_EQ(gone.Int(2), 0);
  storage::Statement a = db.Prepare("SELECT group_concat(user || ':' || action, ' ') FROM audit_log");
  ASSERT_TRUE(a.Step());
  EXPECT_EQ(a.Text(0), "olga:recording_started olga:recording_stopped rita:export rita:export rita:export olga:trial_deleted");
}

}  // namespace
}  // namespace myolive::api
