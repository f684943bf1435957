#include "formats/c3d.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>

namespace myolive::files {
namespace {

constexpr int kBlock = 512;
constexpr uint8_t kKey = 0x50;

std::string Upper(std::string_view s) {
  std::string u(s);
  for (char& c : u) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

std::string Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\0')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\0')) --e;
  return std::string(s.substr(b, e - b));
}

// Bounds-checked reads in the file's processor format.
class Reader {
 public:
  Reader(std::string_view b, const std::string& source) : b_(b), source_(source) {}
  void set_processor(C3dProcessor p) { p_ = p; }
  [[noreturn]] void Fail(const std::string& what) const {
    throw FormatError(source_ + ": " + what);
  }
  void Need(size_t at, size_t n, const char* what) const {
    if (at > b_.size() || n > b_.size() - at)
      Fail(std::string("truncated: ") + what + " at byte " + std::to_string(at) + " needs " +
           std::to_string(n) + " bytes, the file has " + std::to_string(b_.size()));
  }
  uint8_t U8(size_t at, const char* what) const {
    Need(at, 1, what);
    return static_cast<uint8_t>(b_[at]);
  }
  int8_t I8(size_t at, const char* what) const { return static_cast<int8_t>(U8(at, what)); }
  uint16_t U16(size_t at, const char* what) const {
    Need(at, 2, what);
    const auto lo = static_cast<uint8_t>(b_[at]), hi = static_cast<uint8_t>(b_[at + 1]);
    return p_ == C3dProcessor::kSgi ? static_cast<uint16_t>(lo << 8 | hi)
                                    : static_cast<uint16_t>(hi << 8 | lo);
  }
  int16_t I16(size_t at, const char* what) const { return static_cast<int16_t>(U16(at, what)); }
  float F32(size_t at, const char* what) const {
    Need(at, 4, what);
    const auto* u = reinterpret_cast<const uint8_t*>(b_.data() + at);
    return Float(u, p_);
  }
  std::string_view Chars(size_t at, size_t n, const char* what) const {
    Need(at, n, what);
    return b_.substr(at, n);
  }
  size_t size() const { return b_.size(); }
  const uint8_t* data() const { return reinterpret_cast<const uint8_t*>(b_.data()); }

  static float Float(const uint8_t* u, C3dProcessor p) {
    uint32_t bits;
    switch (p) {
      case C3dProcessor::kIntel:
        bits = uint32_t(u[0]) | uint32_t(u[1]) << 8 | uint32_t(u[2]) << 16 | uint32_t(u[3]) << 24;
        return std::bit_cast<float>(bits);
      case C3dProcessor::kSgi:
        bits = uint32_t(u[3]) | uint32_t(u[2]) << 8 | uint32_t(u[1]) << 16 | uint32_t(u[0]) << 24;
        return std::bit_cast<float>(bits);
      case C3dProcessor::kDec:
      default: {
        // VAX F: two little-endian 16-bit words, the high one first; 0.1f × 2^(e−128).
        bits = uint32_t(u[2]) | uint32_t(u[3]) << 8 | uint32_t(u[0]) << 16 | uint32_t(u[1]) << 24;
        const int e = static_cast<int>(bits >> 23 & 0xff);
        if (e == 0) return 0.0f;
        const double mant = 1.0 + static_cast<double>(bits & 0x7fffff) / 8388608.0;
        const double v = std::ldexp(mant, e - 129);
        return static_cast<float>(bits >> 31 ? -v : v);
      }
    }
  }

 private:
  std::string_view b_;
  const std::string& source_;
  C3dProcessor p_ = C3dProcessor::kIntel;
};

void ParseParameters(const Reader& r, size_t start, size_t end, C3dFile* f) {
  std::map<int, std::string> groups, group_descriptions;
  std::vector<int> group_of;
  size_t pos = start + 4;
  int count = 0;
  while (pos + 2 <= end) {
    const int8_t name_len = r.I8(pos, "parameter name length");
    const int8_t id = r.I8(pos + 1, "parameter group id");
    if (name_len == 0 || id == 0) break;
    const size_t n = static_cast<size_t>(std::abs(name_len));
    const std::string name = Upper(Trim(r.Chars(pos + 2, n, "parameter name")));
    const size_t off_at = pos + 2 + n;
    const int16_t offset = r.I16(off_at, "parameter offset");
    size_t body = off_at + 2;
    if (id < 0) {
      groups[-id] = name;
      const uint8_t dl = r.U8(body, "group description length");
      group_descriptions[-id] = std::string(r.Chars(body + 1, dl, "group description"));
    } else {
      C3dParameter p;
      p.name = name;
      p.type = r.I8(body, "parameter type");
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4)
        r.Fail("parameter " + name + ": unknown data type " + std::to_string(p.type));
      const uint8_t nd = r.U8(body + 1, "parameter dimension count");
      if (nd > 7) r.Fail("parameter " + name + ": " + std::to_string(nd) + " dimensions (at most 7)");
      size_t elements = 1;
      for (int d = 0; d < nd; ++d) {
        p.dims.push_back(r.U8(body + 2 + d, "parameter dimension"));
        elements *= static_cast<size_t>(p.dims.back());
      }
      size_t data = body + 2 + nd;
      const size_t width = static_cast<size_t>(std::abs(p.type));
      if (data + elements * width > end)
        r.Fail("parameter " + name + ": its " + std::to_string(elements * width) +
               " bytes of data run past the parameter section");
      if (p.type == -1) {
        const size_t len = nd == 0 ? 1 : static_cast<size_t>(p.dims[0]);
        const size_t strings = len == 0 ? 0 : elements / len;
        for (size_t s = 0; s < strings; ++s)
          p.strings.push_back(Trim(r.Chars(data + s * len, len, "parameter string")));
      } else {
        p.numbers.resize(elements);
        for (size_t e = 0; e < elements; ++e) {
          const size_t at = data + e * width;
          p.numbers[e] = p.type == 1   ? r.I8(at, "parameter byte")
                         : p.type == 2 ? r.I16(at, "parameter integer")
                                       : r.F32(at, "parameter float");
        }
      }
      data += elements * width;
      const uint8_t dl = r.U8(data, "parameter description length");
      p.description = std::string(r.Chars(data + 1, dl, "parameter description"));
      group_of.push_back(id);
      f->parameters.push_back(std::move(p));
    }
    if (++count > 100000) r.Fail("more than 100000 parameters");
    if (offset == 0) break;
    if (offset < 0) r.Fail("parameter " + name + ": negative offset to the next one");
    pos = off_at + static_cast<size_t>(offset);
  }
  for (size_t i = 0; i < f->parameters.size(); ++i) {
    const auto g = groups.find(group_of[i]);
    f->parameters[i].group = g == groups.end() ? "GROUP" + std::to_string(group_of[i]) : g->second;
  }
}

// A parameter value used as a count, an index or a type. Counts are stored as signed 16-bit
// words (65535 reads −1) or as floats; anything that is not a finite number in range fails.
int Whole(const Reader& r, double v, const std::string& what, bool unsigned16 = true) {
  if (!std::isfinite(v) || std::abs(v) > 2147483647.0)
    r.Fail(what + " is " + std::to_string(v) + ", not a count");
  long n = std::lround(v);
  if (unsigned16 && n < 0 && n >= -32768) n += 65536;
  if (unsigned16 && n < 0) r.Fail(what + " is " + std::to_string(n) + ", not a count");
  return static_cast<int>(n);
}

double Number(const C3dFile& f, const char* group, const char* name, double fallback) {
  const C3dParameter* p = f.Find(group, name);
  return p && !p->numbers.empty() ? p->numbers[0] : fallback;
}

// LABELS, then LABELS2, LABELS3, … (files with more than 255 entries).
std::vector<std::string> Strings(const C3dFile& f, const char* group, const std::string& name) {
  std::vector<std::string> out;
  for (int k = 1;; ++k) {
    const C3dParameter* p = f.Find(group, k == 1 ? name : name + std::to_string(k));
    if (!p) break;
    out.insert(out.end(), p->strings.begin(), p->strings.end());
  }
  return out;
}

std::vector<std::string> Named(std::vector<std::string> labels, size_t n, const char* prefix) {
  labels.resize(std::max(labels.size(), n));
  for (size_t i = 0; i < labels.size(); ++i)
    if (labels[i].empty()) labels[i] = prefix + std::to_string(i + 1);
  labels.resize(n);
  return labels;
}

double MomentUnitToSi(const std::string& units) {
  const std::string u = Upper(units);
  if (u.find("MM") != std::string::npos) return 1e-3;
  if (u.find("CM") != std::string::npos) return 1e-2;
  return 1;
}

void ParsePlates(const Reader& r, C3dFile* f) {
  const int used = Whole(r, Number(*f, "FORCE_PLATFORM", "USED", 0), "FORCE_PLATFORM:USED");
  if (used <= 0) return;
  const C3dParameter* type = f->Find("FORCE_PLATFORM", "TYPE");
  const C3dParameter* channel = f->Find("FORCE_PLATFORM", "CHANNEL");
  const C3dParameter* corners = f->Find("FORCE_PLATFORM", "CORNERS");
  const C3dParameter* origin = f->Find("FORCE_PLATFORM", "ORIGIN");
  const C3dParameter* cal = f->Find("FORCE_PLATFORM", "CAL_MATRIX");
  if (!type || !channel || !corners || !origin)
    r.Fail("FORCE_PLATFORM:USED is " + std::to_string(used) +
           " but TYPE, CHANNEL, CORNERS or ORIGIN is missing");
  const size_t n = static_cast<size_t>(used);
  const size_t per = channel->dims.empty() ? 1 : static_cast<size_t>(channel->dims[0]);
  if (type->numbers.size() < n || corners->numbers.size() < 12 * n ||
      origin->numbers.size() < 3 * n || channel->numbers.size() < per * n)
    r.Fail("FORCE_PLATFORM parameters describe fewer than USED = " + std::to_string(used) + " plates");
  int cal_index = 0;
  for (size_t p = 0; p < n; ++p) {
    C3dForcePlate plate;
    plate.type = Whole(r, type->numbers[p], "FORCE_PLATFORM:TYPE", false);
    const size_t need = plate.type == 3 ? 8 : 6;
    if (plate.type < 1 || plate.type > 4)
      r.Fail("force plate " + std::to_string(p + 1) + ": TYPE " + std::to_string(plate.type) +
             " is not supported (1, 2, 3 or 4)");
    if (per < need)
      r.Fail("force plate " + std::to_string(p + 1) + ": TYPE " + std::to_string(plate.type) +
             " needs " + std::to_string(need) + " channels, CHANNEL has " + std::to_string(per));
    for (size_t c = 0; c < need; ++c) {
      const int ch = Whole(r, channel->numbers[p * per + c], "FORCE_PLATFORM:CHANNEL") - 1;
      if (ch < 0 || ch >= f->num_analog())
        r.Fail("force plate " + std::to_string(p + 1) + ": CHANNEL " + std::to_string(ch + 1) +
               " is not one of the " + std::to_string(f->num_analog()) + " analog channels");
      plate.channels.push_back(ch);
    }
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) plate.corners[k][a] = corners->numbers[p * 12 + k * 3 + a];
    for (int a = 0; a < 3; ++a) plate.origin[a] = origin->numbers[p * 3 + a];
    if (plate.type == 4) {
      // CAL_MATRIX(6, 6, n), one per TYPE-4 plate in order: outputs = C · inputs, the first
      // index (the output row) varying fastest — the moment columns then hold the large
      // entries (c3d.org's sample_10, whose TYPE-4 file gives TYPE-2's forces: tested).
      const size_t at = static_cast<size_t>(cal_index++) * 36;
      if (!cal || cal->numbers.size() < at + 36)
        r.Fail("force plate " + std::to_string(p + 1) + ": TYPE 4 without its 6×6 CAL_MATRIX");
      plate.cal.resize(6, 6);
      for (int row = 0; row < 6; ++row)
        for (int col = 0; col < 6; ++col) plate.cal(row, col) = cal->numbers[at + row + 6 * col];
    }
    // Moment units, then the plausibility check on the data.
    const double length = MomentUnitToSi(f->point_units);
    if (plate.type == 1 || plate.type == 2) {
      const std::string& u = f->analog_units[plate.channels[plate.type == 1 ? 5 : 3]];
      plate.moment_to_si = u.empty() ? length : MomentUnitToSi(u);
    } else {
      plate.moment_to_si = length;
    }
    if (plate.type == 2 && plate.moment_to_si == 1 && f->analog.rows() > 0) {
      double fmax = 0, mmax = 0;
      for (int k = 0; k < 3; ++k) {
        fmax = std::max(fmax, f->analog.col(plate.channels[k]).cwiseAbs().maxCoeff());
        mmax = std::max(mmax, f->analog.col(plate.channels[3 + k]).cwiseAbs().maxCoeff());
      }
      if (fmax > 50 && mmax > 5 * fmax) {
        plate.moment_to_si = 1e-3;
        f->warnings.push_back("force plate " + std::to_string(p + 1) +
                              ": moments labelled N·m reach " + std::to_string(mmax / fmax) +
                              " m × the largest force; read as N·mm");
      }
    }
    // The baseline over FORCE_PLATFORM:ZERO's frames (unloaded plates' offsets: without it the
    // centre of pressure of c3d.org's TYPE-3 file runs up to 0.2 m off its plates at low loads).
    plate.baseline.assign(plate.channels.size(), 0.0);
    if (const C3dParameter* zero = f->Find("FORCE_PLATFORM", "ZERO"); zero && zero->numbers.size() >= 2) {
      const long first = Whole(r, zero->numbers[0], "FORCE_PLATFORM:ZERO"),
                 last = Whole(r, zero->numbers[1], "FORCE_PLATFORM:ZERO");
      const long rows = f->analog.rows(), apf = f->analog_per_frame;
      if (first >= 1 && last >= first && last * apf <= rows && apf > 0)
        for (size_t k = 0; k < plate.channels.size(); ++k)
          plate.baseline[k] = f->analog.col(plate.channels[k]).segment((first - 1) * apf, (last - first + 1) * apf).mean();
    }
    f->plates.push_back(std::move(plate));
  }
}

void ParseEvents(const Reader& r, C3dFile* f) {
  const C3dParameter* times = f->Find("EVENT", "TIMES");
  if (times) {
    const std::vector<std::string> labels = Strings(*f, "EVENT", "LABELS");
    const std::vector<std::string> contexts = Strings(*f, "EVENT", "CONTEXTS");
    const size_t n = std::min(static_cast<size_t>(Whole(r, Number(*f, "EVENT", "USED", 0), "EVENT:USED")),
                              times->numbers.size() / 2);
    for (size_t e = 0; e < n; ++e)
      f->events.push_back({e < contexts.size() ? contexts[e] : "",
                           e < labels.size() ? labels[e] : "",
                           60 * times->numbers[2 * e] + times->numbers[2 * e + 1]});
    return;
  }
  // The header's event block: key 12345 at word 150, count at word 151, times from word 153,
  // four-character labels from word 199.
  if (r.U16(298, "header event key") != 12345) return;
  const int n = std::min<int>(r.I16(300, "header event count"), 18);
  for (int e = 0; e < n; ++e)
    f->events.push_back({"", Trim(r.Chars(396 + 4 * e, 4, "header event label")),
                         r.F32(304 + 4 * e, "header event time")});
}

}  // namespace

const C3dParameter* C3dFile::Find(std::string_view group, std::string_view name) const {
  const std::string g = Upper(group), n = Upper(name);
  for (const C3dParameter& p : parameters)
    if (p.group == g && p.name == n) return &p;
  return nullptr;
}

std::string_view WithoutSubject(std::string_view label) {
  const size_t colon = label.rfind(':');
  return colon == std::string_view::npos ? label : label.substr(colon + 1);
}

int C3dFile::Point(std::string_view label) const {
  for (int i = 0; i < num_points(); ++i)
    if (point_labels[i] == label) return i;
  for (int i = 0; i < num_points(); ++i)
    if (WithoutSubject(point_labels[i]) == label) return i;
  return -1;
}

C3dFile ReadC3d(std::string_view bytes, const std::string& source) {
  Reader r(bytes, source);
  if (bytes.size() < kBlock) r.Fail("not a C3D file: shorter than its 512-byte header");
  if (r.U8(1, "header key") != kKey)
    r.Fail("not a C3D file: byte 2 is " + std::to_string(r.U8(1, "key")) + ", not 80");
  const size_t param_block = r.U8(0, "parameter block");
  if (param_block < 1) r.Fail("the header points to parameter block 0");
  const size_t param_start = (param_block - 1) * kBlock;
  const uint8_t proc = r.U8(param_start + 3, "processor type");
  if (proc < 84 || proc > 86)
    r.Fail("unknown processor type " + std::to_string(proc) + " (84 Intel, 85 DEC, 86 SGI)");
  C3dFile f;
  f.processor = static_cast<C3dProcessor>(proc);
  r.set_processor(f.processor);
  const size_t param_blocks = r.U8(param_start + 2, "parameter block count");
  const size_t param_end = std::min(param_start + std::max<size_t>(param_blocks, 1) * kBlock, r.size());
  ParseParameters(r, param_start, param_end, &f);

  // Counts: the parameters where present (they can exceed the header's 16 bits).
  const int header_points = r.U16(2, "header point count");
  const int header_analog = r.U16(4, "header analog count");
  const int first = r.U16(6, "header first frame"), last = r.U16(8, "header last frame");
  const float header_scale = r.F32(12, "header scale");
  const int data_block = r.U16(16, "header data start");
  const int header_apf = r.U16(18, "header analog samples per frame");
  const float header_rate = r.F32(20, "header frame rate");

  const int points = Whole(r, Number(f, "POINT", "USED", header_points), "POINT:USED");
  f.point_scale = Number(f, "POINT", "SCALE", header_scale);
  f.point_rate = Number(f, "POINT", "RATE", header_rate);
  if (!std::isfinite(f.point_scale) || f.point_scale == 0)
    r.Fail("POINT:SCALE is " + std::to_string(f.point_scale) + " (must be finite and non-zero)");
  if (!std::isfinite(f.point_rate) || f.point_rate <= 0)
    r.Fail("the frame rate is " + std::to_string(f.point_rate) + " Hz");
  f.float_storage = f.point_scale < 0;
  long frames = last >= first ? last - first + 1 : 0;
  f.first_frame = first;
  if (const C3dParameter* s = f.Find("TRIAL", "ACTUAL_START_FIELD");
      s && s->numbers.size() >= 2) {
    const C3dParameter* e = f.Find("TRIAL", "ACTUAL_END_FIELD");
    if (e && e->numbers.size() >= 2) {
      auto u32 = [&](const C3dParameter* p) {  // two 16-bit words, the low one first
        return static_cast<long>(Whole(r, p->numbers[0], "TRIAL:ACTUAL_*_FIELD") & 0xffff) +
               65536L * (Whole(r, p->numbers[1], "TRIAL:ACTUAL_*_FIELD") & 0xffff);
      };
      if (u32(e) >= u32(s)) f.first_frame = static_cast<int>(u32(s)), frames = u32(e) - u32(s) + 1;
    }
  }
  int apf = header_apf;
  int channels = 0;
  if (const C3dParameter* used = f.Find("ANALOG", "USED"); used && !used->numbers.empty()) {
    channels = Whole(r, used->numbers[0], "ANALOG:USED");
  } else if (apf > 0) {
    channels = header_analog / apf;
  }
  if (channels == 0) apf = 0;
  if (channels > 0 && apf <= 0) {
    const double rate = Number(f, "ANALOG", "RATE", 0);
    apf = Whole(r, rate / f.point_rate, "ANALOG:RATE / POINT:RATE", false);
    if (apf <= 0) r.Fail(std::to_string(channels) + " analog channels but no samples per frame");
  }
  f.analog_per_frame = apf;
  const size_t word = f.float_storage ? 4 : 2;
  const size_t frame_words = 4 * static_cast<size_t>(points) + static_cast<size_t>(apf) * channels;
  const size_t frame_bytes = frame_words * word;
  const size_t data_start = static_cast<size_t>(Whole(r, Number(f, "POINT", "DATA_START", data_block), "POINT:DATA_START"));
  if (data_start < 1) r.Fail("POINT:DATA_START is 0");
  const size_t data_at = (data_start - 1) * kBlock;
  if (frames > 0 && frame_bytes > 0) {
    if (data_at > r.size() || static_cast<size_t>(frames) > (r.size() - data_at) / frame_bytes)
      r.Fail("truncated: " + std::to_string(frames) + " frames of " + std::to_string(frame_bytes) +
             " bytes from block " + std::to_string(data_start) + " need " +
             std::to_string(data_at + frames * frame_bytes) + " bytes, the file has " +
             std::to_string(r.size()));
  } else if (frame_bytes == 0) {  // nothing stored per frame: no 32-bit count to believe
    frames = last >= first ? last - first + 1 : 0;
  }

  f.point_units = "mm";
  if (const C3dParameter* u = f.Find("POINT", "UNITS"); u && !u->strings.empty())
    f.point_units = u->strings[0];
  f.point_labels = Named(Strings(f, "POINT", "LABELS"), points, "P");
  f.point_descriptions = Strings(f, "POINT", "DESCRIPTIONS");
  f.point_descriptions.resize(points);
  f.analog_labels = Named(Strings(f, "ANALOG", "LABELS"), channels, "A");
  f.analog_units = Strings(f, "ANALOG", "UNITS");
  f.analog_units.resize(channels);

  // Analog conversion: (raw − OFFSET) · GEN_SCALE · SCALE per channel.
  std::vector<double> scale(channels, 1.0), offset(channels, 0.0);
  if (const C3dParameter* s = f.Find("ANALOG", "SCALE"))
    for (int c = 0; c < channels && c < static_cast<int>(s->numbers.size()); ++c) scale[c] = s->numbers[c];
  if (const C3dParameter* o = f.Find("ANALOG", "OFFSET"))
    for (int c = 0; c < channels && c < static_cast<int>(o->numbers.size()); ++c) offset[c] = o->numbers[c];
  const double gen_scale = Number(f, "ANALOG", "GEN_SCALE", 1.0);
  bool unsigned_analog = false;
  if (const C3dParameter* fm = f.Find("ANALOG", "FORMAT"); fm && !fm->strings.empty())
    unsigned_analog = Upper(fm->strings[0]) == "UNSIGNED";
  if (unsigned_analog)  // OFFSET is then stored as an unsigned word too
    for (double& o : offset) o = o < 0 ? o + 65536 : o;

  f.points.resize(frames, 3 * points);
  f.residuals.resize(frames, points);
  f.analog.resize(frames * apf, channels);
  const double pscale = std::abs(f.point_scale);
  const uint8_t* base = r.data() + data_at;
  for (long fr = 0; fr < frames; ++fr) {
    const uint8_t* w = base + fr * frame_bytes;
    auto value = [&](size_t k) -> double {
      const uint8_t* u = w + k * word;
      if (f.float_storage) return Reader::Float(u, f.processor);
      const uint16_t v = f.processor == C3dProcessor::kSgi ? static_cast<uint16_t>(u[0] << 8 | u[1])
                                                            : static_cast<uint16_t>(u[1] << 8 | u[0]);
      return static_cast<int16_t>(v);
    };
    for (int p = 0; p < points; ++p) {
      const double x = value(4 * p), y = value(4 * p + 1), z = value(4 * p + 2);
      const double res = value(4 * p + 3);
      // The fourth word: camera mask in the high byte, residual / |scale| in the low byte;
      // negative: the point is invalid.
      if (res < 0 || !std::isfinite(x + y + z + res)) {
        f.points.block<1, 3>(fr, 3 * p).setConstant(NAN);
        f.residuals(fr, p) = -1;
        continue;
      }
      const double s = f.float_storage ? 1.0 : pscale;
      f.points(fr, 3 * p) = x * s;
      f.points(fr, 3 * p + 1) = y * s;
      f.points(fr, 3 * p + 2) = z * s;
      f.residuals(fr, p) = std::floor(std::fmod(res, 256.0)) * pscale;
    }
    for (int a = 0; a < apf; ++a)
      for (int c = 0; c < channels; ++c) {
        const size_t k = 4 * static_cast<size_t>(points) + static_cast<size_t>(a) * channels + c;
        double raw = value(k);
        if (unsigned_analog && !f.float_storage && raw < 0) raw += 65536;
        f.analog(fr * apf + a, c) = (raw - offset[c]) * gen_scale * scale[c];
      }
  }
  ParsePlates(r, &f);
  ParseEvents(r, &f);
  return f;
}

C3dFile ReadC3dFile(const std::string& path) { return ReadC3d(ReadBinaryFile(path), path); }

C3dWrench PlateWrench(const C3dFile& file, int plate, int sample) {
  const C3dForcePlate& p = file.plates.at(plate);
  auto ch = [&](int k) { return file.analog(sample, p.channels[k]) - (k < static_cast<int>(p.baseline.size()) ? p.baseline[k] : 0.0); };
  const double length = MomentUnitToSi(file.point_units);  // point units → m
  const double moment = p.moment_to_si;
  C3dWrench w;
  switch (p.type) {
    case 1: {  // Fx Fy Fz COPx COPy Tz; COP on the surface relative to its centre
      w.force = {ch(0), ch(1), ch(2)};
      const Eigen::Vector3d r = (Eigen::Vector3d(ch(3), ch(4), 0) + p.origin) * length;
      w.moment = r.cross(w.force) + Eigen::Vector3d(0, 0, ch(5) * moment);
      break;
    }
    case 2:
      w.force = {ch(0), ch(1), ch(2)};
      w.moment = Eigen::Vector3d(ch(3), ch(4), ch(5)) * moment;
      break;
    case 3: {  // Kistler: fx12 fx34 fy14 fy23 fz1 fz2 fz3 fz4; ORIGIN = (a, b, az0)
      const double a = p.origin.x(), b = p.origin.y(), az0 = p.origin.z();
      const double fx = ch(0) + ch(1), fy = ch(2) + ch(3);
      w.force = {fx, fy, ch(4) + ch(5) + ch(6) + ch(7)};
      // About the centre of the surface (az0 below the sensors' plane in plate axes).
      w.moment = Eigen::Vector3d(b * (ch(4) + ch(5) - ch(6) - ch(7)) + az0 * fy,
                                 a * (-ch(4) + ch(5) + ch(6) - ch(7)) - az0 * fx,
                                 b * (-ch(0) + ch(1)) + a * (ch(2) - ch(3))) *
                 moment;
      break;
    }
    case 4: {
      Eigen::Matrix<double, 6, 1> in;
      for (int k = 0; k < 6; ++k) in[k] = ch(k);
      const Eigen::Matrix<double, 6, 1> out = p.cal * in;
      w.force = out.head<3>();
      w.moment = out.tail<3>() * moment;
      break;
    }
    default:
      break;
  }
  return w;
}

// ---- writing ----
namespace {

class Writer {
 public:
  explicit Writer(C3dProcessor p) : p_(p) {}
  std::string bytes;
  void U8(uint8_t v) { bytes.push_back(static_cast<char>(v)); }
  void I16(int v) {
    const auto u = static_cast<uint16_t>(v);
    if (p_ == C3dProcessor::kSgi) U8(u >> 8), U8(u & 0xff);
    else U8(u & 0xff), U8(u >> 8);
  }
  void F32(double v) {
    const float f = static_cast<float>(v);
    const uint32_t bits = std::bit_cast<uint32_t>(f);
    if (p_ == C3dProcessor::kIntel) {
      for (int k = 0; k < 4; ++k) U8(bits >> (8 * k) & 0xff);
    } else if (p_ == C3dProcessor::kSgi) {
      for (int k = 3; k >= 0; --k) U8(bits >> (8 * k) & 0xff);
    } else {
      uint32_t vax = 0;
      if (f != 0 && std::isfinite(f)) {
        int e;
        const double m = std::frexp(std::abs(static_cast<double>(f)), &e);  // [0.5, 1)
        if (e + 128 < 1 || e + 128 > 255) throw std::invalid_argument("value out of the DEC float range");
        const auto mant = static_cast<uint32_t>(std::lround((m * 2 - 1) * 8388608.0)) & 0x7fffff;
        vax = (f < 0 ? 0x80000000u : 0) | static_cast<uint32_t>(e + 128) << 23 | mant;
      }
      U8(vax >> 16 & 0xff), U8(vax >> 24), U8(vax & 0xff), U8(vax >> 8 & 0xff);
    }
  }
  void Pad() { bytes.resize((bytes.size() + kBlock - 1) / kBlock * kBlock, '\0'); }
  void Put16At(size_t at, int v) {
    const auto u = static_cast<uint16_t>(v);
    if (p_ == C3dProcessor::kSgi) bytes[at] = static_cast<char>(u >> 8), bytes[at + 1] = static_cast<char>(u);
    else bytes[at] = static_cast<char>(u), bytes[at + 1] = static_cast<char>(u >> 8);
  }

 private:
  C3dProcessor p_;
};

// A parameter to write: numbers (type 2 or 4) or strings.
struct Out {
  int group;
  std::string name;
  int type;
  std::vector<int> dims;
  std::vector<double> numbers;
  std::vector<std::string> strings;
};

Out Strs(int group, std::string name, const std::vector<std::string>& s) {
  size_t len = 1;
  for (const auto& x : s) len = std::max(len, x.size());
  if (len > 255) throw std::invalid_argument(name + ": a string longer than 255 characters");
  if (s.size() > 255) throw std::invalid_argument(name + ": more than 255 strings");
  return {group, std::move(name), -1, {static_cast<int>(len), static_cast<int>(s.size())}, {}, s};
}
Out Nums(int group, std::string name, int type, std::vector<int> dims, std::vector<double> v) {
  return {group, std::move(name), type, std::move(dims), std::move(v), {}};
}

void WriteParameter(Writer* w, const Out& o) {
  w->U8(static_cast<uint8_t>(o.name.size()));
  w->U8(static_cast<uint8_t>(o.group));
  w->bytes += o.name;
  const size_t off_at = w->bytes.size();
  w->I16(0);
  w->U8(static_cast<uint8_t>(static_cast<int8_t>(o.type)));
  w->U8(static_cast<uint8_t>(o.dims.size()));
  for (int d : o.dims) w->U8(static_cast<uint8_t>(d));
  if (o.type == -1) {
    const size_t len = static_cast<size_t>(o.dims[0]);
    for (const std::string& s : o.strings) w->bytes += s + std::string(len - s.size(), ' ');
  } else {
    for (double v : o.numbers) o.type == 2 ? w->I16(static_cast<int>(v)) : w->F32(v);
  }
  w->U8(0);  // no description
  w->Put16At(off_at, static_cast<int>(w->bytes.size() - off_at));
}

}  // namespace

std::string WriteC3d(const C3dFile& f) {
  const int np = f.num_points(), nf = f.num_frames(), na = f.num_analog();
  const int apf = na > 0 ? f.analog_per_frame : 0;
  if (f.points.cols() != 3 * np || f.residuals.rows() != nf || f.residuals.cols() != np)
    throw std::invalid_argument("C3D: points and residuals do not match the labels");
  if (na > 0 && (apf <= 0 || f.analog.rows() != static_cast<long>(nf) * apf))
    throw std::invalid_argument("C3D: analog rows must be frames × analog_per_frame");
  if (np > 65535 || nf > 65535 || na > 65535 || !(f.point_rate > 0))
    throw std::invalid_argument("C3D: too many points, frames or channels, or no frame rate");
  if (static_cast<int>(f.analog_units.size()) != na && !f.analog_units.empty())
    throw std::invalid_argument("C3D: analog units do not match the channels");

  // Storage scales: float (POINT:SCALE = −s) or integers with s = the largest value / 32000.
  double max_abs = 0;
  for (long i = 0; i < f.points.size(); ++i)
    if (std::isfinite(f.points.data()[i])) max_abs = std::max(max_abs, std::abs(f.points.data()[i]));
  const double s = max_abs > 0 ? max_abs / 32000 : 0.1;
  const double point_scale = f.float_storage ? -s : s;
  std::vector<double> analog_scale(na, 1.0);
  if (!f.float_storage)
    for (int c = 0; c < na; ++c) {
      const double m = f.analog.rows() > 0 ? f.analog.col(c).cwiseAbs().maxCoeff() : 0;
      analog_scale[c] = m > 0 ? m / 32000 : 1.0;
    }

  std::vector<Out> params;
  auto labels = [&](int g, const std::string& name, const std::vector<std::string>& all) {
    for (size_t k = 0; k * 255 < std::max<size_t>(all.size(), 1); ++k) {
      std::vector<std::string> part(all.begin() + std::min(all.size(), k * 255),
                                    all.begin() + std::min(all.size(), k * 255 + 255));
      params.push_back(Strs(g, k == 0 ? name : name + std::to_string(k + 1), part));
    }
  };
  params.push_back(Nums(1, "USED", 2, {}, {static_cast<double>(np)}));
  params.push_back(Nums(1, "SCALE", 4, {}, {point_scale}));
  params.push_back(Nums(1, "RATE", 4, {}, {f.point_rate}));
  params.push_back(Nums(1, "FRAMES", 2, {}, {static_cast<double>(static_cast<int16_t>(nf))}));
  params.push_back(Nums(1, "DATA_START", 2, {}, {0}));  // patched below
  params.push_back(Strs(1, "UNITS", {f.point_units}));
  labels(1, "LABELS", f.point_labels);
  std::vector<std::string> desc = f.point_descriptions;
  desc.resize(np);
  labels(1, "DESCRIPTIONS", desc);
  for (const auto& [name, values] : f.point_strings) labels(1, name, values);
  params.push_back(Nums(2, "USED", 2, {}, {static_cast<double>(na)}));
  params.push_back(Nums(2, "RATE", 4, {}, {f.analog_rate()}));
  params.push_back(Nums(2, "GEN_SCALE", 4, {}, {1.0}));
  params.push_back(Nums(2, "SCALE", 4, {na}, analog_scale));
  params.push_back(Nums(2, "OFFSET", 2, {na}, std::vector<double>(na, 0.0)));
  params.push_back(Strs(2, "FORMAT", {"SIGNED"}));
  labels(2, "LABELS", f.analog_labels);
  std::vector<std::string> units = f.analog_units;
  units.resize(na);
  labels(2, "UNITS", units);
  const int nplates = static_cast<int>(f.plates.size());
  std::vector<double> type, channel, corners, origin, cal;
  int per = 6;
  for (const auto& p : f.plates) per = std::max(per, p.type == 3 ? 8 : 6);
  for (const auto& p : f.plates) {
    type.push_back(p.type);
    for (int c = 0; c < per; ++c)
      channel.push_back(c < static_cast<int>(p.channels.size()) ? p.channels[c] + 1 : 0);
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) corners.push_back(p.corners[k][a]);
    for (int a = 0; a < 3; ++a) origin.push_back(p.origin[a]);
    if (p.type == 4)
      for (int col = 0; col < 6; ++col)
        for (int row = 0; row < 6; ++row) cal.push_back(p.cal(row, col));
  }
  params.push_back(Nums(3, "USED", 2, {}, {static_cast<double>(nplates)}));
  params.push_back(Nums(3, "TYPE", 2, {nplates}, type));
  params.push_back(Nums(3, "ZERO", 2, {2}, {1, 0}));
  params.push_back(Nums(3, "CHANNEL", 2, {per, nplates}, channel));
  params.push_back(Nums(3, "CORNERS", 4, {3, 4, nplates}, corners));
  params.push_back(Nums(3, "ORIGIN", 4, {3, nplates}, origin));
  if (!cal.empty()) params.push_back(Nums(3, "CAL_MATRIX", 4, {6, 6, static_cast<int>(cal.size() / 36)}, cal));
  const int ne = static_cast<int>(f.events.size());
  if (ne > 255) throw std::invalid_argument("C3D: more than 255 events");
  std::vector<std::string> ev_labels, ev_contexts;
  std::vector<double> ev_times;
  for (const auto& e : f.events) {
    ev_labels.push_back(e.label);
    ev_contexts.push_back(e.context);
    const double minutes = std::floor(e.time / 60);
    ev_times.push_back(minutes);
    ev_times.push_back(e.time - 60 * minutes);
  }
  params.push_back(Nums(4, "USED", 2, {}, {static_cast<double>(ne)}));
  params.push_back(Strs(4, "LABELS", ev_labels));
  params.push_back(Strs(4, "CONTEXTS", ev_contexts));
  params.push_back(Nums(4, "TIMES", 4, {2, ne}, ev_times));
  const long first = std::max(f.first_frame, 1), last = first + nf - 1;
  params.push_back(Nums(5, "ACTUAL_START_FIELD", 2, {2},
                        {static_cast<double>(static_cast<int16_t>(first & 0xffff)),
                         static_cast<double>(static_cast<int16_t>(first >> 16))}));
  params.push_back(Nums(5, "ACTUAL_END_FIELD", 2, {2},
                        {static_cast<double>(static_cast<int16_t>(last & 0xffff)),
                         static_cast<double>(static_cast<int16_t>(last >> 16))}));

  Writer w(f.processor);
  w.bytes.assign(kBlock, '\0');
  // Parameter section from block 2.
  w.U8(1), w.U8(kKey), w.U8(0), w.U8(static_cast<uint8_t>(f.processor));
  const char* group_names[] = {"POINT", "ANALOG", "FORCE_PLATFORM", "EVENT", "TRIAL"};
  for (int g = 0; g < 5; ++g) {
    const std::string n = group_names[g];
    w.U8(static_cast<uint8_t>(n.size()));
    w.U8(static_cast<uint8_t>(static_cast<int8_t>(-(g + 1))));
    w.bytes += n;
    w.I16(3);  // offset field + description length byte
    w.U8(0);
  }
  size_t data_start_at = 0;
  for (const Out& o : params) {
    if (o.group == 1 && o.name == "DATA_START") data_start_at = w.bytes.size() + 2 + o.name.size() + 2 + 2;
    WriteParameter(&w, o);
  }
  w.U8(0), w.U8(0);  // end of parameters
  w.Pad();
  const int param_blocks = static_cast<int>(w.bytes.size() / kBlock) - 1;
  if (param_blocks > 255) throw std::invalid_argument("C3D: parameter section over 255 blocks");
  w.bytes[kBlock + 2] = static_cast<char>(param_blocks);
  const int data_block = param_blocks + 2;
  w.Put16At(data_start_at, data_block);

  // Header.
  Writer h(f.processor);
  h.U8(2), h.U8(kKey);
  h.I16(np), h.I16(na * apf), h.I16(static_cast<int>(std::min(first, 65535L))),
      h.I16(static_cast<int>(std::min(last, 65535L))), h.I16(0);
  h.F32(point_scale);
  h.I16(data_block), h.I16(apf);
  h.F32(f.point_rate);
  h.bytes.resize(kBlock, '\0');
  w.bytes.replace(0, kBlock, h.bytes);

  // Data.
  for (int fr = 0; fr < nf; ++fr) {
    for (int p = 0; p < np; ++p) {
      const bool valid = f.residuals(fr, p) >= 0 && f.points.block<1, 3>(fr, 3 * p).allFinite();
      const double res_word = valid ? std::min(255.0, std::round(f.residuals(fr, p) / s)) : -1;
      for (int a = 0; a < 3; ++a) {
        const double v = valid ? f.points(fr, 3 * p + a) : 0;
        f.float_storage ? w.F32(v) : w.I16(static_cast<int>(std::lround(v / s)));
      }
      f.float_storage ? w.F32(res_word) : w.I16(static_cast<int>(res_word));
    }
    for (int a = 0; a < apf; ++a)
      for (int c = 0; c < na; ++c) {
        const double v = f.analog(static_cast<long>(fr) * apf + a, c) / analog_scale[c];
        f.float_storage ? w.F32(v) : w.I16(std::isfinite(v) ? static_cast<int>(std::lround(v)) : 0);
      }
  }
  w.Pad();
  return std::move(w.bytes);
}

void WriteC3dFile(const std::string& path, const C3dFile& file) {
  const std::string bytes = WriteC3d(file);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error(path + ": cannot write");
}

}  // namespace myolive::files
