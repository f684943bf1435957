// OptiTrack NatNet messages (PROTOCOLS.md §OptiTrack NatNet): every message is
// `u16 id, u16 nDataBytes` + payload, little-endian. Frames of data in the layouts of NatNet 2.5
// to 4.1 (4.2–4.4 are read as 4.1, whose per-section sizes let a reader skip what it does not
// know), server info, connect and model definitions; an encoder for the emulator and for the
// 4.x layouts, of which no public capture exists.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace myolive::natnet {

enum MessageId : uint16_t {
  kConnect = 0, kServerInfo = 1, kRequest = 2, kResponse = 3, kRequestModelDef = 4,
  kModelDef = 5, kRequestFrameOfData = 6, kFrameOfData = 7, kMessageString = 8,
  kDisconnect = 9, kKeepAlive = 10, kDisconnectByTimeout = 11, kEchoRequest = 12,
  kEchoResponse = 13, kDiscovery = 14, kUnrecognizedRequest = 100,
};

constexpr uint16_t kCommandPort = 1510, kDataPort = 1511;
constexpr const char* kMulticastGroup = "239.255.42.99";

struct ParseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Version {
  int major = 3, minor = 0;
  bool AtLeast(int ma, int mi) const { return major > ma || (major == ma && minor >= mi); }
  std::string ToString() const { return std::to_string(major) + "." + std::to_string(minor); }
};

struct MarkerSet {
  std::string name;
  std::vector<Eigen::Vector3f> markers;
};

struct RigidBody {
  int32_t id = 0;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Vector4f quaternion = Eigen::Vector4f(0, 0, 0, 1);  // x, y, z, w
  float mean_error = 0;
  int16_t params = 0;  // bit 0: tracking valid (≥ 2.6)
  std::vector<Eigen::Vector3f> markers;  // < 3.0 only
  std::vector<int32_t> marker_ids;
  std::vector<float> marker_sizes;
};

struct Skeleton {
  int32_t id = 0;
  std::vector<RigidBody> bones;
};

struct LabeledMarker {
  int32_t id = 0;  // model id << 16 | marker id
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  float size = 0;
  int16_t params = 0;  // 0x01 occluded, 0x02 point-cloud solved, 0x04 model solved, 0x10 unlabeled
  float residual = 0;  // m (≥ 3.0)
  int model_id() const { return id >> 16 & 0xffff; }
  int marker_id() const { return id & 0xffff; }
  bool occluded() const { return params & 0x01; }
};

// Force plates and devices: per channel, the analog samples of this mocap frame.
struct AnalogDevice {
  int32_t id = 0;
  std::vector<std::vector<float>> channels;
};

struct FrameOfData {
  int32_t frame_number = 0;
  std::vector<MarkerSet> marker_sets;
  std::vector<Eigen::Vector3f> other_markers;  // legacy unlabeled list
  std::vector<RigidBody> rigid_bodies;
  std::vector<Skeleton> skeletons;
  std::vector<LabeledMarker> labeled_markers;
  std::vector<AnalogDevice> force_plates, devices;
  float latency = 0;  // < 3.0
  uint32_t timecode = 0, timecode_subframe = 0;
  double timestamp = 0;  // s
  uint64_t camera_mid_exposure = 0, camera_data_received = 0, transmit = 0;  // ≥ 3.0, ticks
  uint32_t precision_seconds = 0, precision_fraction = 0;                    // ≥ 4.0
  int16_t params = 0;  // 0x01 recording, 0x02 tracked models changed
  int assets_skipped = 0;  // ≥ 4.1: asset entries, skipped by their section size
};

// The NatNet message header of a datagram; throws ParseError when it is shorter than 4 bytes or
// its nDataBytes does not match the datagram.
struct Header {
  uint16_t id;
  uint16_t size;
};
Header ReadHeader(std::string_view datagram);

// Parses a NAT_FRAMEOFDATA datagram (header included) into `out`, reusing its vectors' storage
// (no allocation once they have grown). Throws ParseError naming the section and offset on
// truncated, oversized or inconsistent input.
void ParseFrame(std::string_view datagram, Version version, FrameOfData* out);
// The frame layout of `version`, header included; ≥ 4.1 with section sizes.
std::string EncodeFrame(const FrameOfData& frame, Version version);

// sSender: name (256 bytes, NUL-terminated), application version, NatNet version.
struct Sender {
  std::string name;
  uint8_t version[4] = {0, 0, 0, 0};
  uint8_t natnet_version[4] = {0, 0, 0, 0};
};
struct ServerInfo {
  Sender sender;
  bool has_connection_info = false;  // NatNet ≥ 3.0 servers
  uint64_t clock_frequency = 0;     // high-resolution ticks per second
  uint16_t data_port = kDataPort;
  bool multicast = true;
  uint8_t multicast_group[4] = {239, 255, 42, 99};
  Version natnet() const { return {sender.natnet_version[0], sender.natnet_version[1]}; }
};
ServerInfo ParseServerInfo(std::string_view datagram);
std::string EncodeServerInfo(const ServerInfo& info);
Sender ParseConnect(std::string_view datagram);  // NAT_CONNECT or NAT_DISCOVERY
std::string EncodeConnect(const Sender& client);
std::string EncodeMessage(MessageId id, std::string_view payload = {});

// Model definitions: the marker sets' names (what the client needs to name labeled markers) and
// the force plates' descriptions; other datasets are skipped (≥ 4.1 by their sizes).
struct ForcePlateDescription {
  int32_t id = 0;
  std::string serial;
  float width = 0, length = 0;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Matrix<float, 12, 12> calibration = Eigen::Matrix<float, 12, 12>::Zero();
  Eigen::Matrix<float, 4, 3> corners = Eigen::Matrix<float, 4, 3>::Zero();
  int32_t plate_type = 0, channel_data_type = 0;
  std::vector<std::string> channel_names;
};
struct ModelDef {
  std::vector<std::pair<std::string, std::vector<std::string>>> marker_sets;
  struct RigidBodyDef {
    std::string name;
    int32_t id = 0, parent = -1;
  };
  std::vector<RigidBodyDef> rigid_bodies;
  std::vector<ForcePlateDescription> force_plates;
};
ModelDef ParseModelDef(std::string_view datagram, Version version);
// Marker sets only (what the emulator describes).
std::string EncodeModelDef(const ModelDef& def, Version version);

}  // namespace myolive::natnet
