#include "drivers/natnet/natnet.h"

#include <algorithm>
#include <bit>
#include <cstring>

namespace myolive::natnet {
namespace {

// Bounds-checked little-endian reads; every failure names the section and the offset.
class Cursor {
 public:
  Cursor(std::string_view b, size_t at) : b_(b), at_(at) {}
  size_t at() const { return at_; }
  size_t left() const { return b_.size() - at_; }
  void Need(size_t n, const char* what) const {
    if (n > left())
      throw ParseError(std::string("truncated in ") + what + " at byte " + std::to_string(at_) +
                       ": needs " + std::to_string(n) + ", " + std::to_string(left()) + " left");
  }
  template <class T>
  T Get(const char* what) {
    Need(sizeof(T), what);
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));  // the hosts we build for are little-endian
    at_ += sizeof(T);
    return v;
  }
  Eigen::Vector3f Vec3(const char* what) {
    Need(12, what);
    Eigen::Vector3f v;
    std::memcpy(v.data(), b_.data() + at_, 12);
    at_ += 12;
    return v;
  }
  // A count whose elements take at least `min_bytes` each: negative or larger than what is
  // left is an error (this bounds every allocation by the datagram's size).
  int Count(const char* what, size_t min_bytes) {
    const int32_t n = Get<int32_t>(what);
    if (n < 0 || (min_bytes > 0 && static_cast<size_t>(n) > left() / min_bytes))
      throw ParseError(std::string("bad count ") + std::to_string(n) + " in " + what + " at byte " +
                       std::to_string(at_ - 4) + " (" + std::to_string(left()) + " bytes left)");
    return n;
  }
  void CString(std::string* out, const char* what) {
    const void* end = std::memchr(b_.data() + at_, '\0', left());
    if (!end) throw ParseError(std::string("unterminated string in ") + what + " at byte " + std::to_string(at_));
    const size_t n = static_cast<const char*>(end) - (b_.data() + at_);
    out->assign(b_.data() + at_, n);
    at_ += n + 1;
  }
  void Skip(size_t n, const char* what) {
    Need(n, what);
    at_ += n;
  }

 private:
  std::string_view b_;
  size_t at_;
};

class Out {
 public:
  std::string b;
  template <class T>
  void Put(T v) {
    char buf[sizeof(T)];
    std::memcpy(buf, &v, sizeof(T));
    b.append(buf, sizeof(T));
  }
  void Vec3(const Eigen::Vector3f& v) { b.append(reinterpret_cast<const char*>(v.data()), 12); }
  void CString(const std::string& s) { b.append(s.c_str(), s.size() + 1); }
  // A section size placeholder (≥ 4.1) and its patch.
  size_t SizeSlot(bool sized) {
    if (!sized) return std::string::npos;
    Put<int32_t>(0);
    return b.size();
  }
  void PatchSize(size_t slot) {
    if (slot == std::string::npos) return;
    const int32_t n = static_cast<int32_t>(b.size() - slot);
    std::memcpy(&b[slot - 4], &n, 4);
  }
};

// The per-section byte size (≥ 4.1): read, and the section's end checked against it.
struct Section {
  Cursor* c;
  size_t end = std::string::npos;
  const char* what;
  Section(Cursor* cursor, bool sized, const char* name) : c(cursor), what(name) {
    if (!sized) return;
    const int32_t size = c->Get<int32_t>(name);
    if (size < 0 || static_cast<size_t>(size) > c->left())
      throw ParseError(std::string("bad section size ") + std::to_string(size) + " of " + name);
    end = c->at() + static_cast<size_t>(size);
  }
  void Finish() {
    if (end != std::string::npos && c->at() != end)
      throw ParseError(std::string("section ") + what + " ends at byte " + std::to_string(c->at()) +
                       ", its size says " + std::to_string(end));
  }
};

void ReadRigidBody(Cursor* c, Version v, RigidBody* rb) {
  rb->id = c->Get<int32_t>("rigid body");
  rb->position = c->Vec3("rigid body");
  c->Need(16, "rigid body");
  for (int k = 0; k < 4; ++k) rb->quaternion[k] = c->Get<float>("rigid body");
  rb->markers.clear(), rb->marker_ids.clear(), rb->marker_sizes.clear();
  if (v.major < 3) {
    const int m = c->Count("rigid body markers", v.major >= 2 ? 20 : 12);
    for (int i = 0; i < m; ++i) rb->markers.push_back(c->Vec3("rigid body markers"));
    if (v.major >= 2) {
      for (int i = 0; i < m; ++i) rb->marker_ids.push_back(c->Get<int32_t>("rigid body marker ids"));
      for (int i = 0; i < m; ++i) rb->marker_sizes.push_back(c->Get<float>("rigid body marker sizes"));
    }
  }
  rb->mean_error = v.major >= 2 ? c->Get<float>("rigid body error") : 0;
  rb->params = v.AtLeast(2, 6) ? c->Get<int16_t>("rigid body params") : 0;
}

void WriteRigidBody(Out* o, Version v, const RigidBody& rb) {
  o->Put(rb.id);
  o->Vec3(rb.position);
  for (int k = 0; k < 4; ++k) o->Put(rb.quaternion[k]);
  if (v.major < 3) {
    o->Put(static_cast<int32_t>(rb.markers.size()));
    for (const auto& m : rb.markers) o->Vec3(m);
    if (v.major >= 2) {
      for (size_t i = 0; i < rb.markers.size(); ++i) o->Put(i < rb.marker_ids.size() ? rb.marker_ids[i] : 0);
      for (size_t i = 0; i < rb.markers.size(); ++i) o->Put(i < rb.marker_sizes.size() ? rb.marker_sizes[i] : 0.f);
    }
  }
  if (v.major >= 2) o->Put(rb.mean_error);
  if (v.AtLeast(2, 6)) o->Put(rb.params);
}

constexpr size_t kRigidBodyMin = 4 + 12 + 16;

void ReadAnalog(Cursor* c, bool sized, const char* what, std::vector<AnalogDevice>* out) {
  const int n = c->Count(what, 8);
  Section s(c, sized, what);
  out->resize(n);
  for (AnalogDevice& d : *out) {
    d.id = c->Get<int32_t>(what);
    const int channels = c->Count(what, 4);
    d.channels.resize(channels);
    for (auto& ch : d.channels) {
      const int samples = c->Count(what, 4);
      ch.resize(samples);
      for (float& x : ch) x = c->Get<float>(what);
    }
  }
  s.Finish();
}

void WriteAnalog(Out* o, bool sized, const std::vector<AnalogDevice>& devices) {
  o->Put(static_cast<int32_t>(devices.size()));
  const size_t slot = o->SizeSlot(sized);
  for (const AnalogDevice& d : devices) {
    o->Put(d.id);
    o->Put(static_cast<int32_t>(d.channels.size()));
    for (const auto& ch : d.channels) {
      o->Put(static_cast<int32_t>(ch.size()));
      for (float s : ch) o->Put(s);
    }
  }
  o->PatchSize(slot);
}

Sender ReadSender(Cursor* c) {
  Sender s;
  c->Need(264, "sSender");
  std::string name;
  name.resize(256);
  for (char& ch : name) ch = c->Get<char>("sSender");
  s.name = name.substr(0, name.find('\0'));
  for (uint8_t& b : s.version) b = c->Get<uint8_t>("sSender");
  for (uint8_t& b : s.natnet_version) b = c->Get<uint8_t>("sSender");
  return s;
}

void WriteSender(Out* o, const Sender& s) {
  std::string name = s.name.substr(0, 255);
  name.resize(256, '\0');
  o->b += name;
  for (uint8_t b : s.version) o->Put(b);
  for (uint8_t b : s.natnet_version) o->Put(b);
}

Cursor Payload(std::string_view d, MessageId expected, const char* what) {
  const Header h = ReadHeader(d);
  if (h.id != expected)
    throw ParseError(std::string("not a ") + what + ": message id " + std::to_string(h.id));
  return Cursor(d, 4);
}

}  // namespace

Header ReadHeader(std::string_view d) {
  if (d.size() < 4) throw ParseError("datagram of " + std::to_string(d.size()) + " bytes: shorter than a NatNet header");
  Header h;
  std::memcpy(&h.id, d.data(), 2);
  std::memcpy(&h.size, d.data() + 2, 2);
  if (h.size != d.size() - 4)
    throw ParseError("message " + std::to_string(h.id) + " says " + std::to_string(h.size) +
                     " payload bytes, the datagram has " + std::to_string(d.size() - 4));
  return h;
}

std::string EncodeMessage(MessageId id, std::string_view payload) {
  if (payload.size() > 65535) throw std::invalid_argument("NatNet payload over 65535 bytes");
  Out o;
  o.Put(static_cast<uint16_t>(id));
  o.Put(static_cast<uint16_t>(payload.size()));
  o.b.append(payload);
  return std::move(o.b);
}

void ParseFrame(std::string_view d, Version v, FrameOfData* f) {
  if (v.major > 4 || (v.major == 4 && v.minor > 1)) v = {4, 1};
  Cursor c = Payload(d, kFrameOfData, "frame of data");
  const bool sized = v.AtLeast(4, 1);
  f->frame_number = c.Get<int32_t>("frame number");
  {
    const int n = c.Count("marker sets", 5);
    Section s(&c, sized, "marker sets");
    f->marker_sets.resize(n);
    for (MarkerSet& ms : f->marker_sets) {
      c.CString(&ms.name, "marker set name");
      const int m = c.Count("marker set markers", 12);
      ms.markers.resize(m);
      for (auto& p : ms.markers) p = c.Vec3("marker set markers");
    }
    s.Finish();
  }
  {
    const int n = c.Count("other markers", 12);
    Section s(&c, sized, "other markers");
    f->other_markers.resize(n);
    for (auto& p : f->other_markers) p = c.Vec3("other markers");
    s.Finish();
  }
  {
    const int n = c.Count("rigid bodies", kRigidBodyMin);
    Section s(&c, sized, "rigid bodies");
    f->rigid_bodies.resize(n);
    for (RigidBody& rb : f->rigid_bodies) ReadRigidBody(&c, v, &rb);
    s.Finish();
  }
  f->skeletons.clear();
  if (v.AtLeast(2, 1)) {
    const int n = c.Count("skeletons", 8);
    Section s(&c, sized, "skeletons");
    f->skeletons.resize(n);
    for (Skeleton& sk : f->skeletons) {
      sk.id = c.Get<int32_t>("skeleton");
      const int bones = c.Count("skeleton bones", kRigidBodyMin);
      sk.bones.resize(bones);
      for (RigidBody& rb : sk.bones) ReadRigidBody(&c, v, &rb);
    }
    s.Finish();
  }
  f->assets_skipped = 0;
  if (sized) {  // assets (4.1): skipped whole by the section size
    const int n = c.Count("assets", 8);
    Section s(&c, true, "assets");
    c.Skip(s.end - c.at(), "assets");
    f->assets_skipped = n;
  }
  f->labeled_markers.clear();
  if (v.AtLeast(2, 4)) {
    const size_t each = 4 + 12 + 4 + (v.AtLeast(2, 6) ? 2 : 0) + (v.major >= 3 ? 4 : 0);
    const int n = c.Count("labeled markers", each);
    Section s(&c, sized, "labeled markers");
    f->labeled_markers.resize(n);
    for (LabeledMarker& m : f->labeled_markers) {
      m.id = c.Get<int32_t>("labeled marker");
      m.position = c.Vec3("labeled marker");
      m.size = c.Get<float>("labeled marker");
      m.params = v.AtLeast(2, 6) ? c.Get<int16_t>("labeled marker params") : 0;
      m.residual = v.major >= 3 ? c.Get<float>("labeled marker residual") : 0;
    }
    s.Finish();
  }
  f->force_plates.clear();
  if (v.AtLeast(2, 9)) ReadAnalog(&c, sized, "force plates", &f->force_plates);
  f->devices.clear();
  if (v.AtLeast(2, 11)) ReadAnalog(&c, sized, "devices", &f->devices);
  f->latency = v.major < 3 ? c.Get<float>("latency") : 0;
  f->timecode = c.Get<uint32_t>("timecode");
  f->timecode_subframe = c.Get<uint32_t>("timecode");
  f->timestamp = v.AtLeast(2, 7) ? c.Get<double>("timestamp") : c.Get<float>("timestamp");
  if (v.major >= 3) {
    f->camera_mid_exposure = c.Get<uint64_t>("timing");
    f->camera_data_received = c.Get<uint64_t>("timing");
    f->transmit = c.Get<uint64_t>("timing");
  }
  if (v.major >= 4) {
    f->precision_seconds = c.Get<uint32_t>("precision timestamp");
    f->precision_fraction = c.Get<uint32_t>("precision timestamp");
  }
  f->params = v.AtLeast(2, 6) ? c.Get<int16_t>("frame params") : 0;
  // The end-of-data tag (i32 0): present in every capture we have but the 2.5 one.
  if (c.left() == 4) {
    if (c.Get<int32_t>("end of data") != 0) throw ParseError("the end-of-data tag is not 0");
  } else if (c.left() != 0) {
    throw ParseError(std::to_string(c.left()) + " bytes after the end of the frame (layout " + v.ToString() + ")");
  }
}

std::string EncodeFrame(const FrameOfData& f, Version v) {
  if (v.major > 4 || (v.major == 4 && v.minor > 1)) v = {4, 1};
  const bool sized = v.AtLeast(4, 1);
  Out o;
  o.Put(f.frame_number);
  o.Put(static_cast<int32_t>(f.marker_sets.size()));
  size_t slot = o.SizeSlot(sized);
  for (const MarkerSet& ms : f.marker_sets) {
    o.CString(ms.name);
    o.Put(static_cast<int32_t>(ms.markers.size()));
    for (const auto& p : ms.markers) o.Vec3(p);
  }
  o.PatchSize(slot);
  o.Put(static_cast<int32_t>(f.other_markers.size()));
  slot = o.SizeSlot(sized);
  for (const auto& p : f.other_markers) o.Vec3(p);
  o.PatchSize(slot);
  o.Put(static_cast<int32_t>(f.rigid_bodies.size()));
  slot = o.SizeSlot(sized);
  for (const RigidBody& rb : f.rigid_bodies) WriteRigidBody(&o, v, rb);
  o.PatchSize(slot);
  if (v.AtLeast(2, 1)) {
    o.Put(static_cast<int32_t>(f.skeletons.size()));
    slot = o.SizeSlot(sized);
    for (const Skeleton& sk : f.skeletons) {
      o.Put(sk.id);
      o.Put(static_cast<int32_t>(sk.bones.size()));
      for (const RigidBody& rb : sk.bones) WriteRigidBody(&o, v, rb);
    }
    o.PatchSize(slot);
  }
  if (sized) {  // no assets
    o.Put<int32_t>(0);
    o.Put<int32_t>(0);
  }
  if (v.AtLeast(2, 4)) {
    o.Put(static_cast<int32_t>(f.labeled_markers.size()));
    slot = o.SizeSlot(sized);
    for (const LabeledMarker& m : f.labeled_markers) {
      o.Put(m.id);
      o.Vec3(m.position);
      o.Put(m.size);
      if (v.AtLeast(2, 6)) o.Put(m.params);
      if (v.major >= 3) o.Put(m.residual);
    }
    o.PatchSize(slot);
  }
  if (v.AtLeast(2, 9)) WriteAnalog(&o, sized, f.force_plates);
  if (v.AtLeast(2, 11)) WriteAnalog(&o, sized, f.devices);
  if (v.major < 3) o.Put(f.latency);
  o.Put(f.timecode);
  o.Put(f.timecode_subframe);
  if (v.AtLeast(2, 7)) o.Put(f.timestamp);
  else o.Put(static_cast<float>(f.timestamp));
  if (v.major >= 3) o.Put(f.camera_mid_exposure), o.Put(f.camera_data_received), o.Put(f.transmit);
  if (v.major >= 4) o.Put(f.precision_seconds), o.Put(f.precision_fraction);
  if (v.AtLeast(2, 6)) o.Put(f.params);
  o.Put<int32_t>(0);  // end of data
  return EncodeMessage(kFrameOfData, o.b);
}

ServerInfo ParseServerInfo(std::string_view d) {
  Cursor c = Payload(d, kServerInfo, "server info");
  ServerInfo s;
  s.sender = ReadSender(&c);
  if (c.left() >= 15) {
    s.has_connection_info = true;
    s.clock_frequency = c.Get<uint64_t>("server info");
    s.data_port = c.Get<uint16_t>("server info");
    s.multicast = c.Get<uint8_t>("server info") != 0;
    for (uint8_t& b : s.multicast_group) b = c.Get<uint8_t>("server info");
  }
  return s;
}

std::string EncodeServerInfo(const ServerInfo& s) {
  Out o;
  WriteSender(&o, s.sender);
  if (s.has_connection_info) {
    o.Put(s.clock_frequency);
    o.Put(s.data_port);
    o.Put(static_cast<uint8_t>(s.multicast));
    for (uint8_t b : s.multicast_group) o.Put(b);
  }
  return EncodeMessage(kServerInfo, o.b);
}

Sender ParseConnect(std::string_view d) {
  const Header h = ReadHeader(d);
  if (h.id != kConnect && h.id != kDiscovery) throw ParseError("not a connect message: id " + std::to_string(h.id));
  Cursor c(d, 4);
  return ReadSender(&c);  // libNatNet 4.4 appends connection options: ignored
}

std::string EncodeConnect(const Sender& client) {
  Out o;
  WriteSender(&o, client);
  return EncodeMessage(kConnect, o.b);
}

ModelDef ParseModelDef(std::string_view d, Version v) {
  Cursor c = Payload(d, kModelDef, "model definition");
  ModelDef def;
  const int n = c.Count("datasets", 4);
  std::string name;
  auto rigid_body = [&](ModelDef::RigidBodyDef* rb) {
    if (v.major >= 2) c.CString(&rb->name, "rigid body description");
    rb->id = c.Get<int32_t>("rigid body description");
    rb->parent = c.Get<int32_t>("rigid body description");
    c.Vec3("rigid body description");
    if (v.major >= 3) {
      const int m = c.Count("rigid body description markers", 16);
      c.Skip(static_cast<size_t>(m) * 16, "rigid body description markers");
      if (v.major >= 4)
        for (int i = 0; i < m; ++i) c.CString(&name, "rigid body marker names");
    }
  };
  for (int k = 0; k < n; ++k) {
    const int32_t type = c.Get<int32_t>("dataset type");
    size_t end = std::string::npos;
    if (v.AtLeast(4, 1)) {
      const int32_t size = c.Get<int32_t>("dataset size");
      if (size < 0 || static_cast<size_t>(size) > c.left()) throw ParseError("bad dataset size " + std::to_string(size));
      end = c.at() + static_cast<size_t>(size);
    }
    switch (type) {
      case 0: {
        auto& ms = def.marker_sets.emplace_back();
        c.CString(&ms.first, "marker set description");
        const int m = c.Count("marker set description", 1);
        for (int i = 0; i < m; ++i) c.CString(&ms.second.emplace_back(), "marker names");
        break;
      }
      case 1:
        rigid_body(&def.rigid_bodies.emplace_back());
        break;
      case 2: {
        c.CString(&name, "skeleton description");
        c.Get<int32_t>("skeleton description");
        const int bones = c.Count("skeleton description", 20);
        for (int i = 0; i < bones; ++i) rigid_body(&def.rigid_bodies.emplace_back());
        break;
      }
      case 3: {
        ForcePlateDescription& fp = def.force_plates.emplace_back();
        fp.id = c.Get<int32_t>("force plate description");
        c.CString(&fp.serial, "force plate description");
        fp.width = c.Get<float>("force plate description");
        fp.length = c.Get<float>("force plate description");
        fp.origin = c.Vec3("force plate description");
        for (int i = 0; i < 12; ++i)
          for (int j = 0; j < 12; ++j) fp.calibration(i, j) = c.Get<float>("force plate calibration");
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 3; ++j) fp.corners(i, j) = c.Get<float>("force plate corners");
        fp.plate_type = c.Get<int32_t>("force plate description");
        fp.channel_data_type = c.Get<int32_t>("force plate description");
        const int ch = c.Count("force plate channels", 1);
        for (int i = 0; i < ch; ++i) c.CString(&fp.channel_names.emplace_back(), "force plate channel names");
        break;
      }
      case 4: {  // device: id, name, serial, device type, channel data type, channel names
        c.Get<int32_t>("device description");
        c.CString(&name, "device description");
        c.CString(&name, "device description");
        c.Get<int32_t>("device description");
        c.Get<int32_t>("device description");
        const int ch = c.Count("device channels", 1);
        for (int i = 0; i < ch; ++i) c.CString(&name, "device channel names");
        break;
      }
      case 5:  // camera: name, position, orientation
        c.CString(&name, "camera description");
        c.Skip(28, "camera description");
        break;
      default:
        if (end == std::string::npos)
          throw ParseError("model definition: dataset type " + std::to_string(type) +
                           " cannot be skipped before NatNet 4.1");
    }
    if (end != std::string::npos) {
      if (c.at() > end) throw ParseError("model definition: dataset " + std::to_string(k) + " runs past its size");
      c.Skip(end - c.at(), "dataset");
    }
  }
  return def;
}

std::string EncodeModelDef(const ModelDef& def, Version v) {
  Out o;
  o.Put(static_cast<int32_t>(def.marker_sets.size()));
  for (const auto& [set, names] : def.marker_sets) {
    o.Put<int32_t>(0);
    const size_t slot = o.SizeSlot(v.AtLeast(4, 1));
    o.CString(set);
    o.Put(static_cast<int32_t>(names.size()));
    for (const auto& n : names) o.CString(n);
    o.PatchSize(slot);
  }
  return EncodeMessage(kModelDef, o.b);
}

}  // namespace myolive::natnet
