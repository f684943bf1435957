// NatNet end to end over loopback UDP: our emulator (a NatNet server) → the NatNet client
// source → the real-time pipeline; and the captured Motive session replayed byte for byte.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <boost/asio.hpp>

#include "drivers/natnet/client.h"
#include "drivers/natnet/emulator.h"
#include "drivers/virtual_lab/virtual_lab.h"
#include "myolive/v1/live.pb.h"
#include "server/pipeline/runtime.h"
#include "server/models/model_loader.h"
#include "tests/shared_data.h"
#include "tests/wait_until.h"

namespace myolive::natnet {
namespace {

using namespace std::chrono_literals;

EmulatorOptions FreePorts(Version v, double rate) {
  EmulatorOptions o;
  o.command_port = 0, o.data_port = 0;
  o.version = v;
  o.rate = rate;
  return o;
}

ClientOptions To(const NatNetEmulator& e) {
  ClientOptions c;
  c.command_port = e.command_port();
  return c;
}

vlab::Take Gait(double seconds) {
  vlab::SynthOptions o;
  o.motion = "gait";
  o.duration = seconds;
  o.seed = 4;
  return vlab::GenerateTake(models::BuildModel(models::DefaultModelSpec()), o);
}

TEST(NatNetStream, EveryFrameArrivesWithItsPointsInEveryVersion) {
  const vlab::Take take = Gait(0.5);
  for (Version v : {Version{2, 9}, Version{3, 0}, Version{4, 1}}) {
    SCOPED_TRACE(v.ToString());
    NatNetEmulator server(StreamFromMarkers(take.markers, v), FreePorts(v, 500));
    NatNetSource client(To(server));
    pipeline::SourceFrame f;
    for (int fr = 0; fr < take.num_frames(); ++fr) {
      ASSERT_TRUE(client.Next(&f)) << fr;
      EXPECT_DOUBLE_EQ(f.time, take.time[fr]);
      // Visible markers, in order, back in z-up axes to float precision.
      int k = 0;
      for (int m = 0; m < take.markers.num_markers(); ++m) {
        const Eigen::Vector3d p = take.markers.xyz.row(fr).segment<3>(3 * m).transpose();
        if (!p.allFinite()) continue;
        ASSERT_LT(k, f.points.cols());
        EXPECT_LT((f.points.col(k++) - p).norm(), 1e-6);
      }
      EXPECT_EQ(k, f.points.cols());
    }
    server.Wait();
    const pipeline::SourceStatus s = client.status();
    EXPECT_TRUE(s.connected);
    EXPECT_EQ(s.frames, static_cast<uint64_t>(take.num_frames()));
    EXPECT_EQ(s.errors, 0u) << s.last_error;
    EXPECT_EQ(client.server_info().natnet().minor, v.minor);
    ASSERT_EQ(client.model_def().marker_sets.size(), 1u);
    EXPECT_EQ(client.model_def().marker_sets[0].second, take.markers.names);
  }
}

// Whether this machine delivers multicast on the loopback interface (containers may not).
bool LoopbackMulticastWorks() {
  namespace asio = boost::asio;
  using asio::ip::udp;
  asio::io_context io;
  boost::system::error_code ec;
  udp::socket r(io), s(io);
  r.open(udp::v4(), ec);
  r.set_option(asio::socket_base::reuse_address(true), ec);
  r.bind(udp::endpoint(udp::v4(), 0), ec);
  r.set_option(asio::ip::multicast::join_group(asio::ip::make_address_v4(kMulticastGroup),
                                               asio::ip::address_v4::loopback()), ec);
  if (ec) return false;
  s.open(udp::v4(), ec);
  s.set_option(asio::ip::multicast::outbound_interface(asio::ip::address_v4::loopback()), ec);
  s.set_option(asio::ip::multicast::enable_loopback(true), ec);
  s.send_to(asio::buffer("probe", 5), udp::endpoint(asio::ip::make_address(kMulticastGroup), r.local_endpoint().port()), 0, ec);
  if (ec) return false;
  r.non_blocking(true);
  char buf[8];
  for (int i = 0; i < 50; ++i) {
    if (r.receive(asio::buffer(buf), 0, ec) == 5) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

// Multicast datagrams may be lost (a client that joins the group as the stream starts misses
// its first frames): the frames that arrive come in order with their times and no errors, most
// of them arrive, and a watchdog stops the client so that a loss cannot hang the test.
TEST(NatNetStream, MulticastFramesReachAClientThatJoinedTheGroup) {
  if (!LoopbackMulticastWorks()) GTEST_SKIP() << "this machine does not deliver multicast on the loopback interface";
  const vlab::Take take = Gait(0.3);
  EmulatorOptions o = FreePorts({3, 0}, 500);
  o.multicast = true;
  NatNetEmulator server(StreamFromMarkers(take.markers, {3, 0}), o);
  ClientOptions c = To(server);
  c.local = "127.0.0.1";  // the interface the group is joined on
  NatNetSource client(c);
  std::atomic<bool> done{false};
  std::thread watchdog([&] {
    for (int i = 0; i < 100 && !done; ++i) std::this_thread::sleep_for(50ms);
    client.Stop();
  });
  pipeline::SourceFrame f;
  const int n = take.num_frames();
  int received = 0, next = 0;
  while (next < n && client.Next(&f)) {
    while (next < n && take.time[next] < f.time - 1e-9) ++next;  // frames lost before this one
    ASSERT_LT(next, n) << "a frame after the take's end, t = " << f.time;
    EXPECT_DOUBLE_EQ(f.time, take.time[next]);
    ++next, ++received;
  }
  done = true;
  watchdog.join();
  EXPECT_GE(received, 0.8 * n) << received << " of " << n << " frames";
  EXPECT_TRUE(client.server_info().multicast);
  EXPECT_EQ(client.status().errors, 0u) << client.status().last_error;
}

TEST(NatNetStream, TheCapturedMotiveSessionReplaysByteForByte) {
  MYOLIVE_REQUIRE_SHARED_DATA(path, "natnet/python_natnet/raw/traffic_datagrams.nndg");
  Stream capture = StreamFromFile(path, {});
  ASSERT_EQ(capture.frames.size(), 518u);
  EXPECT_NEAR(capture.rate, 120, 1);
  const std::vector<std::string> frames = capture.frames;
  NatNetEmulator server(std::move(capture), FreePorts({3, 0}, 1000));
  NatNetSource client(To(server));
  pipeline::SourceFrame f;
  FrameOfData expected;
  for (size_t i = 0; i < frames.size(); ++i) {
    ASSERT_TRUE(client.Next(&f)) << i;
    ParseFrame(frames[i], {3, 0}, &expected);
    EXPECT_DOUBLE_EQ(f.time, expected.timestamp);
    EXPECT_EQ(f.points.cols(), 6);  // the labeled list: 5 rigid-body markers and 1 unlabeled
  }
  EXPECT_EQ(client.status().errors, 0u);
}

TEST(NatNetStream, EmulatorToClientToPipelineTracks) {
  const vlab::Take take = Gait(3);
  NatNetEmulator server(StreamFromMarkers(take.markers, {3, 0}), FreePorts({3, 0}, 200));
  const biomech::Model reference = models::BuildModel(models::DefaultModelSpec());
  pipeline::TrackerOptions to;
  to.subject_mass = take.mass;
  pipeline::Runtime runtime(reference, to, std::make_unique<NatNetSource>(To(server)), false);
  std::atomic<int> frames{0}, tracked{0};
  runtime.Start([&](std::shared_ptr<const std::string> bytes, std::chrono::steady_clock::time_point) {
    v1::ServerMessage m;
    if (!m.ParseFromString(*bytes) || !m.has_frame()) return;
    ++frames;
    tracked += m.frame().state() == v1::TRACKING;
  });
  server.Wait();
  myolive::testing::WaitUntil([&] { return frames >= take.num_frames(); }, 5s, 50ms);
  const v1::Status s = runtime.status();
  runtime.Stop();
  std::printf("emulator → client → pipeline: %d of %d frames through, %d tracked; source %s, "
              "%.0f Hz measured\n", frames.load(), take.num_frames(), tracked.load(),
              s.source().c_str(), s.source_rate());
  EXPECT_EQ(frames, take.num_frames());
  EXPECT_GT(tracked, take.num_frames() * 9 / 10);
  EXPECT_TRUE(s.source_connected());
  EXPECT_EQ(s.source_errors(), 0u);
  EXPECT_NEAR(s.source_rate(), 200, 20);
}

}  // namespace
}  // namespace myolive::natnet
