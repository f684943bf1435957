// NatNet messages against real captures (NatNet 2.5, 2.7, 2.9 and a whole NatNet 3.0 session)
// and the official SampleClient's printout of 251 of its frames; the 4.x layouts by round trips
// through our encoder (no public capture exists).
#include "drivers/natnet/natnet.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "formats/opensim_files.h"
#include "tests/shared_data.h"

namespace myolive::natnet {
namespace {

std::string Slurp(const std::string& path) { return files::ReadBinaryFile(path); }

// The datagrams of traffic_datagrams.nndg (SOURCES.md: magic, then per record u64 time, src
// ip/port, dst ip/port, u32 length, payload).
std::vector<std::string> Datagrams(const std::string& path) {
  const std::string b = Slurp(path);
  std::vector<std::string> out;
  if (b.compare(0, 8, "NNDG0001") != 0) return out;
  size_t at = 8;
  while (at + 8 + 6 + 6 + 4 <= b.size()) {
    uint32_t n;
    std::memcpy(&n, b.data() + at + 20, 4);
    at += 24;
    out.push_back(b.substr(at, n));
    at += n;
  }
  return out;
}

TEST(NatNet, DecodesTheCapturedNatNet30FrameToItsExpectedValues) {
  MYOLIVE_REQUIRE_SHARED_DATA(path, "natnet/python_natnet/mocapframe_packet_v3.bin");
  const std::string d = Slurp(path);
  FrameOfData f;
  ParseFrame(d, {3, 0}, &f);
  EXPECT_EQ(f.frame_number, 162734);
  EXPECT_EQ(f.marker_sets.size(), 0u);
  EXPECT_EQ(f.other_markers.size(), 5u);
  ASSERT_EQ(f.rigid_bodies.size(), 1u);
  const RigidBody& rb = f.rigid_bodies[0];
  EXPECT_EQ(rb.id, 2);
  EXPECT_FLOAT_EQ(rb.position.x(), 0.1744466f);
  EXPECT_FLOAT_EQ(rb.position.z(), -0.7343040f);
  EXPECT_FLOAT_EQ(rb.quaternion.w(), -0.8573577f);
  EXPECT_FLOAT_EQ(rb.mean_error, 0.0005152203f);
  EXPECT_EQ(rb.params, 1);
  ASSERT_EQ(f.labeled_markers.size(), 6u);
  EXPECT_EQ(f.labeled_markers[0].model_id(), 2);
  EXPECT_EQ(f.labeled_markers[0].marker_id(), 1);
  EXPECT_EQ(f.labeled_markers[0].params, 10);
  EXPECT_FLOAT_EQ(f.labeled_markers[0].residual, 0.0002074828f);
  EXPECT_EQ(f.labeled_markers[5].model_id(), 0);
  EXPECT_EQ(f.labeled_markers[5].marker_id(), 50007);
  EXPECT_EQ(f.labeled_markers[5].params, 18);
  EXPECT_FLOAT_EQ(f.labeled_markers[5].position.y(), 1.5076591f);
  EXPECT_DOUBLE_EQ(f.timestamp, 1356.1166666666666);
  EXPECT_EQ(f.camera_mid_exposure, 1416497730518u);
  EXPECT_EQ(f.camera_data_received, 1416497745808u);
  EXPECT_EQ(f.transmit, 1416497748722u);
  // Our encoder writes the same bytes back.
  EXPECT_EQ(EncodeFrame(f, {3, 0}), d);
}

TEST(NatNet, EveryCapturedPacketDecodes) {
  MYOLIVE_REQUIRE_SHARED_DATA(dir, "natnet/python_natnet");
  // The client's messages: discovery and connect carry the same sSender.
  for (const char* f : {"discovery_packet_v3.bin", "connect_packet_v3.bin"}) {
    const Sender s = ParseConnect(Slurp(dir + "/" + f));
    EXPECT_EQ(s.name, "NatNetLib") << f;
    EXPECT_EQ(s.natnet_version[0], 3) << f;
  }
  EXPECT_EQ(ReadHeader(Slurp(dir + "/requestmodeldef_packet_v3.bin")).id, kRequestModelDef);
  const ServerInfo info = ParseServerInfo(Slurp(dir + "/serverinfo_packet_v3.bin"));
  EXPECT_EQ(info.clock_frequency, 3312787u);
  EXPECT_EQ(info.sender.version[0], 2);
  EXPECT_EQ(info.sender.version[1], 1);
  // Echo request (u64 client time) and response (that time, then the server's ticks).
  const std::string req = Slurp(dir + "/echorequest_packet_v3.bin"), rsp = Slurp(dir + "/echoresponse_packet_v3.bin");
  EXPECT_EQ(ReadHeader(req).id, kEchoRequest);
  EXPECT_EQ(ReadHeader(rsp).id, kEchoResponse);
  uint64_t t_req, t_rsp, server_ticks;
  std::memcpy(&t_req, req.data() + 4, 8);
  std::memcpy(&t_rsp, rsp.data() + 4, 8);
  std::memcpy(&server_ticks, rsp.data() + 12, 8);
  EXPECT_EQ(t_req, 278554190u);
  EXPECT_EQ(t_rsp, t_req);
  EXPECT_EQ(server_ticks, 1416498545924u);
  // The other session's frame: marker sets FakeTree and all (5 each), rigid body 7, four
  // labeled markers of which one is occluded.
  FrameOfData f;
  ParseFrame(Slurp(dir + "/mocapframe_packet_occluded_v3.bin"), {3, 0}, &f);
  EXPECT_EQ(f.frame_number, 269007);
  ASSERT_EQ(f.marker_sets.size(), 2u);
  EXPECT_EQ(f.marker_sets[0].name, "FakeTree");
  EXPECT_EQ(f.marker_sets[0].markers.size(), 5u);
  EXPECT_EQ(f.marker_sets[1].name, "all");
  ASSERT_EQ(f.rigid_bodies.size(), 1u);
  EXPECT_EQ(f.rigid_bodies[0].id, 7);
  ASSERT_EQ(f.labeled_markers.size(), 4u);
  int occluded = 0;
  for (const LabeledMarker& m : f.labeled_markers) occluded += m.occluded();
  EXPECT_EQ(occluded, 1);
}

TEST(NatNet, DecodesTheNatNet2Captures) {
  MYOLIVE_REQUIRE_SHARED_DATA(dir, "natnet/natnet-decode");
  struct Case {
    const char* motive;
    int minor;
    std::vector<std::string> sets;
    size_t other;
  };
  for (const Case& k : {Case{"1.5.0", 5, {"Rigid Body 1", "all"}, 2},
                        Case{"1.7.2", 7, {"Rigid Body 1", "all"}, 2},
                        Case{"1.9.0", 9, {"Triangle", "all"}, 0}}) {
    SCOPED_TRACE(k.motive);
    // The version comes from the server's sSender, as a client learns it.
    const std::string hello = Slurp(dir + "/frame-motive-" + k.motive + "-000.bin");
    const ServerInfo info = ParseServerInfo(hello);
    EXPECT_EQ(info.natnet().major, 2);
    EXPECT_EQ(info.natnet().minor, k.minor);
    EXPECT_FALSE(info.has_connection_info);
    for (const char* n : {"-001.bin", "-002.bin"}) {
      const std::string d = Slurp(dir + "/frame-motive-" + k.motive + n);
      FrameOfData f;
      ParseFrame(d, info.natnet(), &f);
      std::vector<std::string> sets;
      for (const MarkerSet& s : f.marker_sets) sets.push_back(s.name);
      std::sort(sets.begin(), sets.end());
      EXPECT_EQ(sets, k.sets);
      EXPECT_EQ(f.other_markers.size(), k.other);
      EXPECT_EQ(f.rigid_bodies.size(), 1u);
      EXPECT_EQ(f.skeletons.size(), 0u);
      EXPECT_EQ(f.labeled_markers.size(), 3u);
      EXPECT_EQ(f.force_plates.size(), 0u);
      // The rigid body's markers are the labeled markers (both lists from one solve).
      ASSERT_EQ(f.rigid_bodies[0].markers.size(), 3u);
      EXPECT_EQ(EncodeFrame(f, info.natnet()).size(), d.size() + (k.minor == 5 ? 4 : 0));
    }
  }
}

struct Printed {
  double timestamp = 0, software_ms = 0, system_ms = 0;
  std::vector<Eigen::Vector3d> other;
  std::vector<std::array<double, 8>> bodies;  // id, x y z qx qy qz qw
  std::vector<std::array<double, 9>> markers;  // model, marker, occluded, pc, model solved, size, x y z
};

std::map<int, Printed> ReadSampleClient(const std::string& path) {
  std::ifstream in(path);
  std::map<int, Printed> frames;
  Printed* cur = nullptr;
  std::string line;
  bool body_values = false;
  while (std::getline(in, line)) {
    int id;
    double a[9];
    if (std::sscanf(line.c_str(), "FrameID : %d", &id) == 1) {
      cur = &frames[id];
      continue;
    }
    if (!cur) continue;
    if (std::sscanf(line.c_str(), "Timestamp : %lf", &a[0]) == 1) cur->timestamp = a[0];
    else if (std::sscanf(line.c_str(), "Software latency : %lf", &a[0]) == 1) cur->software_ms = a[0];
    else if (std::sscanf(line.c_str(), "System latency : %lf", &a[0]) == 1) cur->system_ms = a[0];
    else if (std::sscanf(line.c_str(), "Other Marker %d : %lf %lf %lf", &id, &a[0], &a[1], &a[2]) == 4)
      cur->other.emplace_back(a[0], a[1], a[2]);
    else if (std::sscanf(line.c_str(), "Rigid Body [ID=%d", &id) == 1)
      cur->bodies.push_back({static_cast<double>(id)}), body_values = false;
    else if (line.find("qx") != std::string::npos) body_values = true;
    else if (body_values && std::sscanf(line.c_str(), " %lf %lf %lf %lf %lf %lf %lf", &a[0], &a[1],
                                        &a[2], &a[3], &a[4], &a[5], &a[6]) == 7) {
      for (int k = 0; k < 7; ++k) cur->bodies.back()[1 + k] = a[k];
      body_values = false;
    } else {
      int m, mk, o, pc, ms;
      if (std::sscanf(line.c_str(),
                      "Labeled Marker [ModelID=%d, MarkerID=%d, Occluded=%d, PCSolved=%d, "
                      "ModelSolved=%d] [size=%lf] [pos=%lf,%lf,%lf]",
                      &m, &mk, &o, &pc, &ms, &a[0], &a[1], &a[2], &a[3]) == 9)
        cur->markers.push_back({double(m), double(mk), double(o), double(pc), double(ms), a[0], a[1], a[2], a[3]});
    }
  }
  return frames;
}

TEST(NatNet, AllCapturedFramesMatchTheOfficialSampleClient) {
  MYOLIVE_REQUIRE_SHARED_DATA(dir, "natnet/python_natnet/raw");
  const std::vector<std::string> datagrams = Datagrams(dir + "/traffic_datagrams.nndg");
  ASSERT_EQ(datagrams.size(), 550u);
  const std::map<int, Printed> golden = ReadSampleClient(dir + "/SampleClient_output.txt");
  ASSERT_EQ(golden.size(), 251u);
  Version version;
  uint64_t frequency = 0;
  int frames = 0, matched = 0;
  FrameOfData f;
  const double tol = 0.005 + 1e-6;  // the printout's two decimals
  for (const std::string& d : datagrams) {
    const Header h = ReadHeader(d);
    if (h.id == kServerInfo) {
      const ServerInfo s = ParseServerInfo(d);
      version = s.natnet();
      frequency = s.clock_frequency;
      EXPECT_EQ(s.sender.name, "Motive");
      EXPECT_EQ(s.data_port, 1511);
      EXPECT_TRUE(s.multicast);
      EXPECT_EQ(s.multicast_group[0], 239);
      // Motive leaves bytes after the name's NUL; everything else re-encodes identically.
      EXPECT_EQ(EncodeServerInfo(s).substr(4 + 256), d.substr(4 + 256));
      continue;
    }
    if (h.id == kModelDef) {
      const ModelDef def = ParseModelDef(d, version);
      ASSERT_EQ(def.marker_sets.size(), 2u);
      EXPECT_EQ(def.marker_sets[0].first, "RaceQuad");
      EXPECT_EQ(def.marker_sets[1].second.size(), 5u);
      EXPECT_EQ(def.marker_sets[1].second[4], "RaceQuad_5");
      ASSERT_EQ(def.rigid_bodies.size(), 1u);
      EXPECT_EQ(def.rigid_bodies[0].id, 2);
      EXPECT_EQ(def.rigid_bodies[0].parent, -1);
      continue;
    }
    if (h.id != kFrameOfData) continue;
    ParseFrame(d, version, &f);
    ++frames;
    const auto g = golden.find(f.frame_number);
    if (g == golden.end()) continue;
    const Printed& p = g->second;
    SCOPED_TRACE("frame " + std::to_string(f.frame_number));
    EXPECT_NEAR(f.timestamp, p.timestamp, tol);
    EXPECT_NEAR(1e3 * (f.transmit - f.camera_data_received) / frequency, p.software_ms, tol);
    EXPECT_NEAR(1e3 * (f.transmit - f.camera_mid_exposure) / frequency, p.system_ms, tol);
    ASSERT_EQ(f.other_markers.size(), p.other.size());
    for (size_t i = 0; i < p.other.size(); ++i)
      EXPECT_LT((f.other_markers[i].cast<double>() - p.other[i]).cwiseAbs().maxCoeff(), tol);
    ASSERT_EQ(f.rigid_bodies.size(), p.bodies.size());
    for (size_t i = 0; i < p.bodies.size(); ++i) {
      EXPECT_EQ(f.rigid_bodies[i].id, p.bodies[i][0]);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.rigid_bodies[i].position[k], p.bodies[i][1 + k], tol);
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(f.rigid_bodies[i].quaternion[k], p.bodies[i][4 + k], tol);
    }
    ASSERT_EQ(f.labeled_markers.size(), p.markers.size());
    for (size_t i = 0; i < p.markers.size(); ++i) {
      const LabeledMarker& m = f.labeled_markers[i];
      EXPECT_EQ(m.model_id(), p.markers[i][0]);
      EXPECT_EQ(m.marker_id(), p.markers[i][1]);
      EXPECT_EQ(m.occluded(), p.markers[i][2] != 0);
      EXPECT_EQ((m.params & 0x02) != 0, p.markers[i][3] != 0);
      EXPECT_EQ((m.params & 0x04) != 0, p.markers[i][4] != 0);
      EXPECT_NEAR(m.size, p.markers[i][5], tol);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(m.position[k], p.markers[i][6 + k], tol);
    }
    ++matched;
  }
  EXPECT_EQ(frames, 518);
  EXPECT_EQ(matched, 251);
}

FrameOfData Rich() {
  FrameOfData f;
  f.frame_number = 77;
  f.marker_sets = {{"all", {Eigen::Vector3f(1, 2, 3), Eigen::Vector3f(4, 5, 6)}}, {"Subject", {}}};
  f.other_markers = {Eigen::Vector3f(0.5f, 0.25f, 1)};
  RigidBody rb;
  rb.id = 3;
  rb.position = {0.1f, 0.2f, 0.3f};
  rb.quaternion = {0, 0, 0.6f, 0.8f};
  rb.mean_error = 0.001f;
  rb.params = 1;
  rb.markers = {Eigen::Vector3f(1, 1, 1)};
  rb.marker_ids = {9};
  rb.marker_sizes = {0.014f};
  f.rigid_bodies = {rb};
  f.skeletons = {{5, {rb, rb}}};
  for (int i = 0; i < 40; ++i) {
    LabeledMarker m;
    m.id = 1 << 16 | i;
    m.position = Eigen::Vector3f(i, -i, 0.5f * i);
    m.size = 0.014f;
    m.params = static_cast<int16_t>(i % 3 == 0 ? 0x11 : 0x02);
    m.residual = 0.0003f;
    f.labeled_markers.push_back(m);
  }
  f.force_plates = {{1, {{1, 2, 3}, {4, 5, 6}}}, {2, {{7}}}};
  f.devices = {{9, {{0.5f, 0.25f}}}};
  f.latency = 4.5f;
  f.timecode = 12;
  f.timecode_subframe = 3;
  f.timestamp = 12.5;
  f.camera_mid_exposure = 100, f.camera_data_received = 200, f.transmit = 300;
  f.precision_seconds = 7, f.precision_fraction = 8;
  f.params = 1;
  return f;
}

TEST(NatNet, EveryLayoutFrom25To41RoundTrips) {
  for (Version v : {Version{2, 5}, Version{2, 7}, Version{2, 9}, Version{2, 11}, Version{3, 0},
                    Version{3, 1}, Version{4, 0}, Version{4, 1}, Version{4, 4}}) {
    SCOPED_TRACE(v.ToString());
    const FrameOfData a = Rich();
    const std::string bytes = EncodeFrame(a, v);
    FrameOfData b;
    ParseFrame(bytes, v, &b);
    EXPECT_EQ(EncodeFrame(b, v), bytes);
    EXPECT_EQ(b.labeled_markers.size(), 40u);
    EXPECT_EQ(b.skeletons.size(), 1u);
    EXPECT_EQ(b.force_plates.size(), v.AtLeast(2, 9) ? 2u : 0u);
    EXPECT_EQ(b.devices.size(), v.AtLeast(2, 11) ? 1u : 0u);
    if (v.AtLeast(2, 9)) {
      EXPECT_EQ(b.force_plates[0].channels[1][2], 6.0f);
    }
    EXPECT_EQ(b.precision_seconds, v.major >= 4 ? 7u : 0u);
    EXPECT_EQ(b.rigid_bodies[0].markers.size(), v.major < 3 ? 1u : 0u);
    // A 4.1 reader skips sections by their sizes: a wrong size is caught.
    if (v.AtLeast(4, 1)) {
      std::string bad = bytes;
      bad[4 + 4 + 4] += 1;  // the marker sets' section size
      EXPECT_THROW(ParseFrame(bad, v, &b), ParseError);
    }
  }
}

TEST(NatNet, RejectsTruncatedOversizedAndGarbageInput) {
  const std::string good = EncodeFrame(Rich(), {3, 0});
  FrameOfData f;
  for (size_t n = 0; n < good.size(); ++n) {
    std::string cut = good.substr(0, n);
    if (n >= 4) {  // keep the header consistent so the body's truncation is what is caught
      const uint16_t size = static_cast<uint16_t>(n - 4);
      std::memcpy(&cut[2], &size, 2);
    }
    if (n == good.size() - 4) continue;  // without its end-of-data tag: still a frame
    EXPECT_THROW(ParseFrame(cut, {3, 0}, &f), ParseError) << n;
  }
  std::string wrong_size = good;
  wrong_size[2] ^= 1;
  try {
    ParseFrame(wrong_size, {3, 0}, &f);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("payload bytes"), std::string::npos);
  }
  // A count of a billion markers is refused before anything is allocated.
  std::string huge = good;
  const int32_t billion = 1000000000;
  std::memcpy(&huge[8], &billion, 4);
  try {
    ParseFrame(huge, {3, 0}, &f);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("bad count"), std::string::npos);
  }
  std::mt19937 rng(2);
  for (int t = 0; t < 5000; ++t) {
    std::string b = good;
    for (int k = 0; k < 4; ++k) b[4 + rng() % (b.size() - 4)] = static_cast<char>(rng());
    try {
      ParseFrame(b, {3, 0}, &f);
    } catch (const ParseError&) {
    }
  }
}

}  // namespace
}  // namespace myolive::natnet
