// Request work off the streaming path (live-stream issue): failed logins back off and are
// audited, a whole 1-hour trial's frames stream in bounded memory, the limits of the login
// limiter hold on their own.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include <google/protobuf/util/json_util.h>

#include "server/api/login_limiter.h"
#include "server/biomech/clinical.h"
#include "server/pipeline/frame_loop.h"
#include "storage/recorder.h"
#include "storage/trials.h"
#include "tests/api/demo_server.h"
#include "tests/storage/temp_db.h"

namespace myolive::api {
namespace {

using namespace testing_server;
using namespace std::chrono_literals;
using LClock = LoginLimiter::Clock;

TEST(LoginLimiter, AccountsAndAddressesBackOffExponentiallyAndHashesAreBudgeted) {
  LoginLimits l;
  l.account_free_failures = 5, l.address_free_failures = 8, l.backoff = 1000ms, l.checks_per_second = 1000;
  LoginLimiter lim(l);
  const LClock::time_point t0 = LClock::now();
  const char* why = "";
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(lim.Admit("ann", "10.0.0.1", &why, t0), LClock::duration::zero()) << i;
    lim.Failed("ann", "10.0.0.1", t0);
  }
  // The fifth failure: a second's wait for ann, from any address; others may go on.
  EXPECT_EQ(lim.Admit("ann", "10.0.0.2", &why, t0 + 1ms), 999ms);
  EXPECT_STREQ(why, "too many failed logins for this account");
  EXPECT_EQ(lim.Admit("ann", "10.0.0.1", &why, t0 + 1001ms), LClock::duration::zero());
  lim.Failed("ann", "10.0.0.1", t0 + 1001ms);  // the sixth: two seconds
  EXPECT_EQ(lim.Admit("ann", "10.0.0.1", &why, t0 + 2000ms), 1001ms);
  EXPECT_EQ(lim.Admit("ann", "10.0.0.1", &why, t0 + 3001ms), LClock::duration::zero());
  lim.Succeeded("ann");  // a right password forgets the account's failures
  EXPECT_EQ(lim.Admit("ann", "10.0.0.3", &why, t0 + 3002ms), LClock::duration::zero());
  // The address: 8 failures over any accounts (6 of ann's so far).
  lim.Failed("bob", "10.0.0.1", t0 + 3002ms);
  lim.Failed("cid", "10.0.0.1", t0 + 3002ms);
  EXPECT_EQ(lim.Admit("dan", "10.0.0.1", &why, t0 + 3003ms), 999ms);
  EXPECT_STREQ(why, "too many failed logins from this address");
  EXPECT_EQ(lim.Admit("dan", "10.0.0.9", &why, t0 + 3003ms), LClock::duration::zero());

  // The hash budget: 2 per second in total.
  l.checks_per_second = 2;
  LoginLimiter slow(l);
  const LClock::time_point t1 = LClock::now();
  EXPECT_EQ(slow.Admit("a", "x", &why, t1), LClock::duration::zero());
  EXPECT_EQ(slow.Admit("b", "y", &why, t1), LClock::duration::zero());
  EXPECT_EQ(slow.Admit("c", "z", &why, t1), 500ms);
  EXPECT_STREQ(why, "the server checks no more passwords this second");
  EXPECT_EQ(slow.Admit("c", "z", &why, t1 + 500ms), LClock::duration::zero());
}

struct Answer {
  int status = 0;
  std::string retry_after, body;
};
Answer Post(uint16_t port, const std::string& target, const std::string& body) {
  const auto res = Exchange(port, target, http::verb::post, body);
  return {static_cast<int>(res.result_int()), std::string(res[http::field::retry_after]), res.body()};
}

TEST(Server, FailedLoginsBackOffWith429AndEveryAttemptIsAudited) {
  const std::string file = testing::TempDb("myolive_logins.db");
  storage::Database db(file);
  storage::AddUser(db, "rita", storage::Role::kReviewer, "rita-password");
  DemoServer demo(&db, nullptr, pipeline::TrackerFilter::kEkfK,
                  [](ServerOptions* o) { o->login_limits.backoff = std::chrono::milliseconds(1500); });
  const std::string wrong = R"({"name":"rita","password":"guess"})", right = R"({"name":"rita","password":"rita-password"})";
  for (int i = 0; i < 5; ++i) EXPECT_EQ(Post(demo.port, "/api/v1/login", wrong).status, 401) << i;
  const auto locked = std::chrono::steady_clock::now();
  // Backing off: wrong and right passwords alike get 429 with Retry-After, no hash is paid.
  const Answer a = Post(demo.port, "/api/v1/login", wrong);
  EXPECT_EQ(a.status, 429) << a.body;
  EXPECT_EQ(a.retry_after, "2");  // 1.5 s, rounded up
  EXPECT_NE(a.body.find("too many failed logins for this account"), std::string::npos) << a.body;
  EXPECT_EQ(Post(demo.port, "/api/v1/login", right).status, 429);
  // Once the back-off has passed, the right password works.
  std::this_thread::sleep_until(locked + std::chrono::milliseconds(1600));
  const Answer ok = Post(demo.port, "/api/v1/login", right);
  EXPECT_EQ(ok.status, 200) << ok.body;
  // Every attempt is in the audit log, with the address.
  storage::Statement s = db.Prepare("SELECT group_concat(action, ' '), min(detail) FROM audit_log WHERE user = 'rita'");
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.Text(0),
            "login_failed login_failed login_failed login_failed login_failed login_throttled login_throttled login");
  EXPECT_NE(s.Text(1).find("127.0.0.1"), std::string::npos) << s.Text(1);
}

// The clinical variables on the wire: names once in the Hello, values in every tracked frame,
// both in GET /api/v1/live/frame; a Ping is answered with the server's clock.
TEST(Server, TheHelloAndTheFramesCarryTheClinicalVariables) {
  DemoServer demo;
  Client ws(demo.port);
  const v1::ServerMessage hello = ws.Read();
  ASSERT_TRUE(hello.has_hello());
  ASSERT_EQ(hello.hello().clinical_size(), 54);
  EXPECT_EQ(hello.hello().clinical(6).id(), "RKneeAngles_X");
  EXPECT_EQ(hello.hello().clinical(6).name(), "Right knee flexion");
  EXPECT_EQ(hello.hello().clinical(6).sign(), "flexion +");
  v1::ClientMessage ping;
  ping.mutable_ping()->set_client_time_ms(1234.5);
  ws.ws.binary(true);
  ws.ws.write(net::buffer(ping.SerializeAsString()));
  const auto sent = std::chrono::steady_clock::now();
  bool pong = false, tracked = false;
  for (int i = 0; i < 3000 && !(pong && tracked); ++i) {
    const v1::ServerMessage m = ws.Read();
    if (m.has_pong()) {
      pong = true;
      EXPECT_EQ(m.pong().client_time_ms(), 1234.5);
      const auto server = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(m.pong().server_steady_ns()));
      EXPECT_GE(server, sent - std::chrono::milliseconds(1));  // the same process's steady clock
      EXPECT_LE(server, std::chrono::steady_clock::now());
    }
    if (m.has_frame() && m.frame().clinical_size() == 54) {
      tracked = true;
      EXPECT_GT(m.frame().clinical(6), -20);  // a knee flexion in degrees
      EXPECT_LT(m.frame().clinical(6), 150);
    }
  }
  EXPECT_TRUE(pong);
  EXPECT_TRUE(tracked);
  int status = 0;
  const std::string json = Get(demo.port, "/api/v1/live/frame", http::verb::get, "", &status);
  ASSERT_EQ(status, 200);
  v1::Frame f;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &f).ok()) << json.substr(0, 300);
  ASSERT_EQ(f.clinical_size(), 54);
  ASSERT_EQ(f.clinical_variables_size(), 54);
  EXPECT_EQ(f.clinical_variables(biomech::kKneeMoment + 1).name(), "Right knee adduction moment (external)");
  EXPECT_EQ(f.clinical_variables(biomech::kKneeMoment + 1).unit(), "N*m/kg");
}

long StatusKiB(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field, 0) == 0) return std::stol(line.substr(std::strlen(field)));
  return -1;
}

// Reads a myolive.v1.FrameList as it streams: counts its frames and checks their order, holding
// no more than one frame's bytes.
class FrameListReader {
 public:
  void Feed(const char* data, size_t n) {
    pending_.append(data, n);
    size_t p = 0;
    while (true) {
      size_t q = p;
      uint64_t tag = 0, len = 0;
      if (!Varint(&q, &tag)) break;
      if (tag == 0x08) {  // trial_id
        if (!Varint(&q, &trial_)) break;
        p = q;
        continue;
      }
      ASSERT_EQ(tag, 0x12u);
      if (!Varint(&q, &len) || pending_.size() - q < len) break;
      v1::Frame f;
      ASSERT_TRUE(f.ParseFromArray(pending_.data() + q, static_cast<int>(len)));
      EXPECT_EQ(f.number(), static_cast<uint64_t>(frames_)) << "in order, none missing";
      if (frames_ == 0) {
        EXPECT_GT(f.body_positions_size(), 0) << "the geometry is recomputed";
      }
      ++frames_;
      p = q + len;
    }
    pending_.erase(0, p);
  }
  long frames() const { return frames_; }
  uint64_t trial() const { return trial_; }

 private:
  bool Varint(size_t* q, uint64_t* v) {
    *v = 0;
    for (int shift = 0; *q < pending_.size(); shift += 7) {
      const auto b = static_cast<uint8_t>(pending_[(*q)++]);
      *v |= uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) return true;
    }
    return false;
  }
  std::string pending_;
  long frames_ = 0;
  uint64_t trial_ = 0;
};

TEST(Server, AWholeHourOfATrialsFramesStreamsInBoundedMemory) {
  const std::string file = testing::TempDb("myolive_hour.db");
  storage::Database db(file);
  const storage::User rita = storage::AddUser(db, "rita", storage::Role::kReviewer, "rita-password");
  const std::string token = storage::IssueToken(db, rita, storage::TokenKind::kApi, 3600);
  // A synthesized 1-hour trial at 100 Hz: one tracked frame of the virtual lab (with its raw
  // frame), renumbered, through the recorder.
  const biomech::Model& model = DefaultModel();
  const vlab::LiveSource lab(model, 2, {{"gait", 3}});
  pipeline::TrackerOptions o;
  o.subject_mass = 70;
  pipeline::FrameLoop loop(model, o);
  v1::ServerMessage msg;
  size_t tracked = 0;
  for (; tracked < lab.frames().size(); ++tracked)
    if (loop.Step(tracked, lab.frames()[tracked], false, msg.mutable_frame()).tracked) break;
  ASSERT_LT(tracked, lab.frames().size());
  constexpr long kFrames = 360000;
  int64_t trial = 0;
  {
    storage::Recorder recorder(file);
    storage::TrialSpec spec;
    spec.name = "an hour";
    spec.camera_rate = 100;
    trial = recorder.Start(spec);
    v1::RawFrame raw;
    for (long i = 0; i < kFrames; ++i) {
      pipeline::SourceFrame in = lab.frames()[tracked];
      in.time = i / 100.0;
      pipeline::EncodeRawFrame(i, in, &raw);
      msg.mutable_frame()->set_number(i);
      msg.mutable_frame()->set_time(in.time);
      recorder.Push(raw, std::make_shared<const std::string>(msg.SerializeAsString()));
      while (i - static_cast<long>(recorder.stats().committed) > 20000) std::this_thread::sleep_for(1ms);
    }
    recorder.Stop();
    ASSERT_EQ(recorder.stats().dropped, 0u);
    ASSERT_EQ(recorder.stats().committed, static_cast<uint64_t>(kFrames));
  }
  DemoServer demo(&db);
  // The peak resident memory from here on (Linux: writing 5 to clear_refs resets VmHWM).
  { std::ofstream("/proc/self/clear_refs") << "5"; }
  const long rss0 = StatusKiB("VmRSS:");
  net::io_context ioc;
  beast::tcp_stream s(ioc);
  s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), demo.port));
  http::request<http::empty_body> req{http::verb::get,
                                      "/api/v1/trials/" + std::to_string(trial) + "/frames?limit=360000&format=protobuf", 11};
  req.set(http::field::host, "127.0.0.1");
  req.set(http::field::authorization, "Bearer " + token);
  http::write(s, req);
  beast::flat_buffer b;
  http::response_parser<http::buffer_body> p;
  p.body_limit(std::numeric_limits<uint64_t>::max());
  http::read_header(s, b, p);
  ASSERT_EQ(p.get().result_int(), 200);
  EXPECT_TRUE(p.get().chunked());
  FrameListReader reader;
  std::vector<char> buf(1 << 16);
  uint64_t bytes = 0;
  while (!p.is_done()) {
    p.get().body().data = buf.data();
    p.get().body().size = buf.size();
    beast::error_code ec;
    http::read(s, b, p, ec);
    if (ec == http::error::need_buffer) ec = {};
    ASSERT_FALSE(ec) << ec.message();
    const size_t n = buf.size() - p.get().body().size;
    bytes += n;
    reader.Feed(buf.data(), n);
  }
  const long peak = StatusKiB("VmHWM:");
  EXPECT_EQ(reader.trial(), static_cast<uint64_t>(trial));
  EXPECT_EQ(reader.frames(), kFrames);
  const double growth_mib = (peak - rss0) / 1024.0;
  std::printf("a 1-hour trial's frames: %.0f MiB streamed, resident memory grew by %.1f MiB at its peak\n",
              bytes / 1048576.0, growth_mib);
  EXPECT_LE(growth_mib, 64);
  // Asking for more than the cap says how much one may ask.
  int status = 0;
  const std::string over = Get(demo.port, "/api/v1/trials/" + std::to_string(trial) + "/frames?limit=360001",
                               http::verb::get, "", &status, {{http::field::authorization, "Bearer " + token}});
  EXPECT_EQ(status, 400);
  EXPECT_NE(over.find("360000"), std::string::npos) << over;
  // An export is built whole: the hour is too long for one (413, saying what to do), ten
  // seconds of it are not.
  const std::string base = "/api/v1/trials/" + std::to_string(trial) + "/export?what=kinematics&format=csv";
  const std::string refused = Get(demo.port, base, http::verb::get, "", &status, {{http::field::authorization, "Bearer " + token}});
  EXPECT_EQ(status, 413);
  EXPECT_NE(refused.find("export a time range"), std::string::npos) << refused;
  const std::string csv = Get(demo.port, base + "&from=10&to=19.995", http::verb::get, "", &status,
                              {{http::field::authorization, "Bearer " + token}});
  EXPECT_EQ(status, 200);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n') - std::count(csv.begin(), csv.end(), '#'), 1 + 1000) << "header and 1000 rows";
  EXPECT_NE(csv.find("# range_s: 10.000000 to 19.995000"), std::string::npos);
}

}  // namespace
}  // namespace myolive::api

namespace myolive {
namespace {

// serve --filter ekf-d through walking (the demo's gait, unlabeled points with ghosts): the
// frames carry, per foot beside the plates, its reaction marked estimated with the estimate's
// centre of pressure on the floor, mostly under that foot (its spread is reported: the estimate's
// moment wanders in some frames).
TEST(FrameLoop, TheEkfDsEstimatedReactionsCarryTheirCentreOfPressure) {
  const biomech::Model& model = testing::DefaultModel();
  const vlab::LiveSource lab(model, 2, {{"gait", 8}});
  pipeline::TrackerOptions o;
  o.subject_mass = 70;
  o.filter = pipeline::TrackerFilter::kEkfD;
  o.rate = 100;
  pipeline::FrameLoop loop(model, o);
  v1::ServerMessage msg;
  int estimated = 0, by_ekf_d = 0;
  std::vector<double> distance;  // of each estimated centre of pressure from its ankle, horizontally
  for (size_t i = 0; i < lab.frames().size(); ++i) {
    loop.Step(i, lab.frames()[i], false, msg.mutable_frame());
    const v1::Frame& f = msg.frame();
    by_ekf_d += f.quality().ekf_d();
    if (!f.quality().ekf_d()) continue;
    const biomech::KinematicsWorkspace& kin = loop.tracker().kinematics();  // the scaled subject's, at the estimate
    for (int s = 0; s < f.feet_size(); ++s) {
      const v1::FootReaction& r = f.feet(s);
      EXPECT_TRUE(!r.estimated() || f.quality().ekf_d());
      if (!r.estimated() || r.force(2) <= 10) continue;
      ++estimated;
      ASSERT_EQ(r.cop_size(), 3);
      EXPECT_EQ(r.plate(), -1);
      EXPECT_NEAR(r.cop(2), 0, 1e-4);
      const Eigen::Vector3d ankle = kin.p_WB[model.feet[s]];
      distance.push_back(std::hypot(r.cop(0) - ankle.x(), r.cop(1) - ankle.y()));
    }
  }
  ASSERT_GT(estimated, 300);
  std::sort(distance.begin(), distance.end());
  const double median = distance[distance.size() / 2], p90 = distance[distance.size() * 9 / 10];
  std::printf("%zu frames, %d by the EKF-D, %d foot-frames estimated; their centres of pressure from the ankle "
              "(horizontally): median %.3f m, 90th percentile %.3f m, worst %.2f m\n",
              lab.frames().size(), by_ekf_d, estimated, median, p90, distance.back());
  EXPECT_LT(median, 0.2);  // the sole's length from the ankle; the estimate wanders beyond it in some frames
}

}  // namespace
}  // namespace myolive
