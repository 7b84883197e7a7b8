#include "formats/c3d.hpp"

#include <bit>
#include <cmath>
#include <algorithm>
#include <cstring>

#include "core/numeric.hpp"
#include "formats/file_bytes.hpp"

namespace mvalign {
namespace {

constexpr std::size_t kBlock = 512;

enum class Processor { kIntel = 84, kDec = 85, kMips = 86 };

// Bounds-checked reads in the file's byte order and float format.
class Bytes {
 public:
  Bytes(std::string_view b, Processor p) : b_(b), p_(p) {}
  std::size_t size() const { return b_.size(); }
  bool has(std::size_t off, std::size_t n) const { return off <= b_.size() && n <= b_.size() - off; }
  std::uint8_t u8(std::size_t off) const { return static_cast<std::uint8_t>(b_[off]); }
  std::int8_t i8(std::size_t off) const { return static_cast<std::int8_t>(b_[off]); }
  std::uint16_t u16(std::size_t off) const {
    const std::uint16_t a = u8(off), b = u8(off + 1);
    return p_ == Processor::kMips ? static_cast<std::uint16_t>(a << 8 | b)
                                  : static_cast<std::uint16_t>(b << 8 | a);
  }
  std::int16_t i16(std::size_t off) const { return static_cast<std::int16_t>(u16(off)); }
  float f32(std::size_t off) const {
    std::uint32_t bits;
    const std::uint32_t b0 = u8(off), b1 = u8(off + 1), b2 = u8(off + 2), b3 = u8(off + 3);
    switch (p_) {
      case Processor::kMips: bits = b0 << 24 | b1 << 16 | b2 << 8 | b3; break;
      case Processor::kDec: {
        // VAX F-float: 16-bit words swapped relative to IEEE, exponent bias 2 higher.
        bits = b1 << 24 | b0 << 16 | b3 << 8 | b2;
        const float f = std::bit_cast<float>(bits);
        return bits == 0 ? 0.0f : f / 4.0f;
      }
      default: bits = b3 << 24 | b2 << 16 | b1 << 8 | b0;
    }
    return std::bit_cast<float>(bits);
  }
  std::string_view str(std::size_t off, std::size_t n) const { return b_.substr(off, n); }

 private:
  std::string_view b_;
  Processor p_;
};

std::string trim(std::string_view s) {
  std::size_t e = s.size();
  while (e > 0 && (s[e - 1] == ' ' || s[e - 1] == '\0')) --e;
  std::size_t b = 0;
  while (b < e && s[b] == ' ') ++b;
  return std::string(s.substr(b, e - b));
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

Status parse_parameters(const Bytes& in, std::size_t start, C3dFile* out) {
  std::map<int, std::string> groups;
  struct Pending { int group; std::string name; C3dParameter param; };
  std::vector<Pending> params;
  std::size_t pos = start + 4;
  for (int guard = 0; guard < 100000; ++guard) {
    if (!in.has(pos, 2)) break;  // ran off the end of the file: treat as the end of the section
    const int nchars = std::abs(static_cast<int>(in.i8(pos)));
    const int id = in.i8(pos + 1);
    if (nchars == 0 || id == 0) break;
    if (!in.has(pos + 2, static_cast<std::size_t>(nchars) + 2))
      return parse_error("parameter section at byte " + std::to_string(pos) + ": truncated name");
    const std::string name = upper(trim(in.str(pos + 2, static_cast<std::size_t>(nchars))));
    const std::size_t offset_pos = pos + 2 + static_cast<std::size_t>(nchars);
    const int next = in.u16(offset_pos);
    std::size_t p = offset_pos + 2;
    if (id < 0) {
      groups[-id] = name;
    } else {
      if (!in.has(p, 2))
        return parse_error("parameter " + name + " at byte " + std::to_string(pos) + ": truncated");
      C3dParameter prm;
      prm.type = in.i8(p);
      const int ndims = in.u8(p + 1);
      p += 2;
      if (prm.type != -1 && prm.type != 1 && prm.type != 2 && prm.type != 4)
        return parse_error("parameter " + name + " at byte " + std::to_string(pos) +
                           ": unknown data type " + std::to_string(prm.type));
      if (!in.has(p, static_cast<std::size_t>(ndims)))
        return parse_error("parameter " + name + ": truncated dimensions");
      std::size_t count = 1;
      for (int d = 0; d < ndims; ++d) {
        prm.dims.push_back(in.u8(p + static_cast<std::size_t>(d)));
        count *= static_cast<std::size_t>(prm.dims.back());
      }
      p += static_cast<std::size_t>(ndims);
      const std::size_t elem = static_cast<std::size_t>(std::abs(prm.type));
      if (!in.has(p, count * elem))
        return parse_error("parameter " + name + " at byte " + std::to_string(pos) +
                           ": data runs past the end of the file");
      if (prm.type == -1) {
        // Char arrays: first dimension is the string length, the rest are the count.
        const std::size_t len = prm.dims.empty() ? 1 : static_cast<std::size_t>(prm.dims[0]);
        const std::size_t n = len == 0 ? 0 : count / len;
        for (std::size_t i = 0; i < n; ++i) prm.strings.push_back(trim(in.str(p + i * len, len)));
      } else {
        prm.numbers.reserve(count);
        for (std::size_t i = 0; i < count; ++i) {
          const std::size_t q = p + i * elem;
          prm.numbers.push_back(prm.type == 1   ? in.u8(q)
                                : prm.type == 2 ? in.i16(q)
                                                : static_cast<double>(in.f32(q)));
        }
      }
      params.push_back({id, name, std::move(prm)});
    }
    if (next == 0) break;
    pos = offset_pos + static_cast<std::size_t>(next);
  }
  for (auto& pd : params) {
    auto g = groups.find(pd.group);
    const std::string group = g == groups.end() ? "GROUP" + std::to_string(pd.group) : g->second;
    out->parameters[group + ":" + pd.name] = std::move(pd.param);
  }
  return Status::ok();
}

const C3dParameter* param(const C3dFile& f, const std::string& key) {
  auto it = f.parameters.find(key);
  return it == f.parameters.end() ? nullptr : &it->second;
}

double number_or(const C3dFile& f, const std::string& key, double fallback) {
  const C3dParameter* p = param(f, key);
  return (p && !p->numbers.empty()) ? p->numbers[0] : fallback;
}

double unit_scale_to_m(const std::string& units, std::vector<std::string>* warnings) {
  std::string u;
  for (char c : units) u.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  if (u == "mm" || u.empty()) {
    if (u.empty()) warnings->push_back("POINT:UNITS missing; assumed millimetres");
    return 1e-3;
  }
  if (u == "cm") return 1e-2;
  if (u == "m") return 1.0;
  if (u == "in" || u == "inch" || u == "inches") return 0.0254;
  warnings->push_back("POINT:UNITS '" + units + "' not recognised; assumed millimetres");
  return 1e-3;
}

}  // namespace

Result<C3dFile> parse_c3d(std::string_view bytes, std::string_view name,
                          const C3dReadOptions& options) {
  const std::string where(name);
  auto fail = [&](const std::string& what) { return Result<C3dFile>(parse_error(where + ": " + what)); };
  if (bytes.size() < kBlock) return fail("file is " + std::to_string(bytes.size()) + " bytes, shorter than the 512-byte C3D header");
  if (static_cast<std::uint8_t>(bytes[1]) != 0x50)
    return fail("byte 2 is not the C3D key 0x50: not a C3D file");
  const int param_block = static_cast<std::uint8_t>(bytes[0]);
  if (param_block < 1) return fail("header names parameter block 0");
  const std::size_t param_start = static_cast<std::size_t>(param_block - 1) * kBlock;
  if (param_start + 4 > bytes.size()) return fail("parameter section (block " + std::to_string(param_block) + ") lies past the end of the file");
  const int proc_code = static_cast<std::uint8_t>(bytes[param_start + 3]);
  Processor proc = Processor::kIntel;
  if (proc_code == 85) proc = Processor::kDec;
  else if (proc_code == 86) proc = Processor::kMips;
  else if (proc_code != 84)
    return fail("unknown processor type " + std::to_string(proc_code) + " in the parameter header (expected 84, 85 or 86)");
  const Bytes in(bytes, proc);

  C3dFile out;
  out.processor = proc == Processor::kIntel ? "intel" : proc == Processor::kDec ? "dec" : "mips";
  if (Status st = parse_parameters(in, param_start, &out); !st) return st.with_context(where);

  // Header fields, overridden by parameters where those exist (they hold the wider values).
  int points = in.u16(2);
  const int analog_per_frame_total = in.u16(4);
  std::int64_t first = in.u16(6);
  std::int64_t last = in.u16(8);
  const float header_scale = in.f32(12);
  int data_block = in.u16(16);
  const float header_rate = in.f32(20);

  points = to_integer<int>(number_or(out, "POINT:USED", points), 0, 65535).value_or(-1);
  double scale = number_or(out, "POINT:SCALE", header_scale);
  double rate = number_or(out, "POINT:RATE", header_rate);
  if (const C3dParameter* p = param(out, "POINT:DATA_START"); p && !p->numbers.empty() && p->numbers[0] > 0)
    data_block = to_integer<int>(p->numbers[0], 1, 65535).value_or(0);
  // TRIAL fields are 32-bit frame numbers stored as two 16-bit words, low word first.
  auto field = [&](const char* key, std::int64_t fallback) -> std::int64_t {
    const C3dParameter* p = param(out, key);
    if (!p || p->numbers.size() < 2) return fallback;
    const auto lo = to_integer<int>(p->numbers[0], -32768, 65535), hi = to_integer<int>(p->numbers[1], -32768, 65535);
    if (!lo || !hi) return fallback;
    return static_cast<std::int64_t>(*lo & 0xFFFF) + 65536LL * (*hi & 0xFFFF);
  };
  first = field("TRIAL:ACTUAL_START_FIELD", first);
  last = field("TRIAL:ACTUAL_END_FIELD", last);
  std::int64_t frames = last - first + 1;
  if (const C3dParameter* p = param(out, "POINT:FRAMES"); p && !p->numbers.empty()) {
    // Some writers store frame counts over 65535 as a float, or as an unsigned int16.
    double n = p->numbers[0];
    if (p->type == 2 && n < 0) n += 65536;
    if (n > static_cast<double>(frames) && last == 65535) frames = to_integer<std::int64_t>(n, 0, 1e9).value_or(frames);
  }

  if (points < 0 || points > 65535) return fail("POINT:USED = " + std::to_string(points) + " is out of range");
  if (frames < 0) return fail("last frame " + std::to_string(last) + " is before first frame " + std::to_string(first));
  if (!(rate > 0) || !std::isfinite(rate)) return fail("point rate " + std::to_string(rate) + " Hz is not positive");
  if (!std::isfinite(scale) || scale == 0) {
    out.markers.source.warnings.push_back("POINT:SCALE is 0 or not finite; assumed float storage");
    scale = -1;
  }
  out.point_scale = scale;
  out.float_storage = scale < 0;

  const int analog_used = to_integer<int>(number_or(out, "ANALOG:USED", 0), 0, 65535).value_or(0);
  out.analog_channels = std::max(analog_used, 0);
  out.analog_rate_hz = number_or(out, "ANALOG:RATE", 0);
  const std::size_t word = out.float_storage ? 4 : 2;
  const std::size_t frame_bytes =
      static_cast<std::size_t>(points) * 4 * word + static_cast<std::size_t>(analog_per_frame_total) * word;

  // Labels: POINT:LABELS, continued by LABELS2, LABELS3 ... for more than 255 points.
  std::vector<std::string> labels;
  for (int k = 1; k < 100 && static_cast<int>(labels.size()) < points; ++k) {
    const C3dParameter* p = param(out, k == 1 ? "POINT:LABELS" : "POINT:LABELS" + std::to_string(k));
    if (!p) break;
    for (const auto& s : p->strings) labels.push_back(s);
  }
  labels.resize(static_cast<std::size_t>(points));
  for (int i = 0; i < points; ++i)
    if (labels[static_cast<std::size_t>(i)].empty()) labels[static_cast<std::size_t>(i)] = "point" + std::to_string(i + 1);

  std::string units = "mm";
  if (const C3dParameter* p = param(out, "POINT:UNITS"); p && !p->strings.empty()) units = p->strings[0];
  else units.clear();
  MarkerSequence& m = out.markers;
  m.source.path = where;
  m.source.format = "c3d";
  m.source.units = units.empty() ? "mm" : units;
  m.source.up_axis = "Z";
  const double to_m = unit_scale_to_m(units, &m.source.warnings);
  m.rate_hz = rate;
  m.first_frame = first;
  m.names = std::move(labels);
  out.last_frame = last;

  if (data_block < 1) return fail("data start block " + std::to_string(data_block) + " is invalid");
  const std::size_t data_start = static_cast<std::size_t>(data_block - 1) * kBlock;
  std::int64_t available = 0;
  if (frame_bytes > 0 && data_start <= bytes.size())
    available = static_cast<std::int64_t>((bytes.size() - data_start) / frame_bytes);
  else if (frame_bytes == 0)
    available = frames;
  if (available < frames) {
    const std::string msg = "truncated: data for " + std::to_string(available) + " of " +
                            std::to_string(frames) + " frames";
    if (!options.allow_truncated) return fail(msg);
    m.source.warnings.push_back(msg);
    frames = available;
  }
  if (frames > (1 << 26)) return fail(std::to_string(frames) + " frames is more than this reader accepts");

  m.resize(static_cast<int>(frames));
  const double coord_scale = out.float_storage ? to_m : std::abs(scale) * to_m;
  const double residual_scale = std::abs(scale) * to_m;
  for (std::int64_t f = 0; f < frames; ++f) {
    const std::size_t fo = data_start + static_cast<std::size_t>(f) * frame_bytes;
    for (int i = 0; i < points; ++i) {
      const std::size_t po = fo + static_cast<std::size_t>(i) * 4 * word;
      double x, y, z, r;
      if (out.float_storage) {
        x = in.f32(po); y = in.f32(po + 4); z = in.f32(po + 8); r = in.f32(po + 12);
      } else {
        x = in.i16(po); y = in.i16(po + 2); z = in.i16(po + 4); r = in.i16(po + 6);
      }
      const std::size_t k = m.at(static_cast<int>(f), i);
      // Residual word: negative means invalid; low byte x |scale| is the residual.
      const bool zero = x == 0 && y == 0 && z == 0;
      if (!(r >= 0) || zero || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
      m.position_m[k] = Eigen::Vector3d(x, y, z) * coord_scale;
      m.valid[k] = 1;
      // Bits 8-15 of the residual word are the camera mask; beyond 16 bits it is not a residual.
      if (const auto rw = to_integer<int>(r, 0, 65535)) m.residual_m[k] = to_float((*rw & 0xFF) * residual_scale);
    }
  }
  return out;
}

Result<C3dFile> read_c3d(const std::filesystem::path& path, const C3dReadOptions& options) {
  Result<std::string> bytes = read_file_bytes(path);
  if (!bytes) return bytes.status();
  return parse_c3d(*bytes, path.string(), options);
}

namespace {

// Little/big-endian and DEC-float writing, the mirror of Bytes.
class Writer {
 public:
  explicit Writer(Processor p) : p_(p) {}
  void u16(std::string* s, std::size_t off, std::uint16_t v) const {
    const char lo = static_cast<char>(v & 0xFF), hi = static_cast<char>(v >> 8);
    (*s)[off] = p_ == Processor::kMips ? hi : lo;
    (*s)[off + 1] = p_ == Processor::kMips ? lo : hi;
  }
  void f32(std::string* s, std::size_t off, float v) const {
    std::uint32_t b = std::bit_cast<std::uint32_t>(p_ == Processor::kDec && v != 0 ? v * 4.0f : v);
    std::uint8_t out[4];
    if (p_ == Processor::kMips) {
      out[0] = static_cast<std::uint8_t>(b >> 24); out[1] = static_cast<std::uint8_t>(b >> 16);
      out[2] = static_cast<std::uint8_t>(b >> 8); out[3] = static_cast<std::uint8_t>(b);
    } else if (p_ == Processor::kDec) {
      out[0] = static_cast<std::uint8_t>(b >> 16); out[1] = static_cast<std::uint8_t>(b >> 24);
      out[2] = static_cast<std::uint8_t>(b); out[3] = static_cast<std::uint8_t>(b >> 8);
    } else {
      out[0] = static_cast<std::uint8_t>(b); out[1] = static_cast<std::uint8_t>(b >> 8);
      out[2] = static_cast<std::uint8_t>(b >> 16); out[3] = static_cast<std::uint8_t>(b >> 24);
    }
    for (int i = 0; i < 4; ++i) (*s)[off + static_cast<std::size_t>(i)] = static_cast<char>(out[i]);
  }
  std::string i16_bytes(int v) const { std::string s(2, '\0'); u16(&s, 0, static_cast<std::uint16_t>(v)); return s; }
  std::string f32_bytes(float v) const { std::string s(4, '\0'); f32(&s, 0, v); return s; }

  // Appends one group (id < 0) or parameter (id > 0) entry in C3D layout.
  void entry(std::string* s, int id, const std::string& name, int type, const std::vector<int>& dims,
             const std::string& data) const {
    s->push_back(static_cast<char>(name.size()));
    s->push_back(static_cast<char>(id));
    *s += name;
    std::string body;
    if (id > 0) {
      body.push_back(static_cast<char>(type));
      body.push_back(static_cast<char>(dims.size()));
      for (int d : dims) body.push_back(static_cast<char>(d));
      body += data;
    }
    body.push_back(0);  // no description
    *s += i16_bytes(static_cast<int>(2 + body.size()));
    *s += body;
  }

 private:
  Processor p_;
};

}  // namespace

std::string write_c3d(const MarkerSequence& m, const C3dWriteOptions& options) {
  const Processor proc = options.processor == "dec" ? Processor::kDec : options.processor == "mips" ? Processor::kMips : Processor::kIntel;
  const Writer w(proc);
  const int points = m.marker_count();
  const float scale = options.float_storage ? -1.0f : static_cast<float>(options.integer_scale_mm);
  std::string params{'\x01', '\x50', '\x00', static_cast<char>(proc)};  // block count patched below
  w.entry(&params, -1, "POINT", 0, {}, "");
  w.entry(&params, 1, "USED", 2, {}, w.i16_bytes(points));
  w.entry(&params, 1, "SCALE", 4, {}, w.f32_bytes(scale));
  w.entry(&params, 1, "RATE", 4, {}, w.f32_bytes(static_cast<float>(m.rate_hz)));
  w.entry(&params, 1, "FRAMES", 2, {}, w.i16_bytes(std::min(m.frame_count, 65535)));
  w.entry(&params, 1, "UNITS", -1, {2}, "mm");
  std::size_t len = 1;
  for (const auto& n : m.names) len = std::max(len, n.size());
  len = std::min<std::size_t>(len, 255);
  std::string labels;
  for (const auto& n : m.names) {
    std::string l = n.substr(0, len);
    l.resize(len, ' ');
    labels += l;
  }
  w.entry(&params, 1, "LABELS", -1, {static_cast<int>(len), points}, labels);
  const std::int64_t first = 1, last = first + m.frame_count - 1;
  w.entry(&params, -2, "TRIAL", 0, {}, "");
  w.entry(&params, 2, "ACTUAL_START_FIELD", 2, {2}, w.i16_bytes(static_cast<int>(first & 0xFFFF)) + w.i16_bytes(static_cast<int>(first >> 16)));
  w.entry(&params, 2, "ACTUAL_END_FIELD", 2, {2}, w.i16_bytes(static_cast<int>(last & 0xFFFF)) + w.i16_bytes(static_cast<int>(last >> 16)));
  params += std::string(2, '\0');  // end of the parameter section
  const std::size_t param_blocks = (params.size() + kBlock - 1) / kBlock;
  params.resize(param_blocks * kBlock, '\0');
  params[2] = static_cast<char>(param_blocks);

  std::string header(kBlock, '\0');
  header[0] = 2;
  header[1] = 0x50;
  w.u16(&header, 2, static_cast<std::uint16_t>(points));
  w.u16(&header, 6, 1);
  w.u16(&header, 8, static_cast<std::uint16_t>(std::min<std::int64_t>(last, 65535)));
  w.f32(&header, 12, scale);
  w.u16(&header, 16, static_cast<std::uint16_t>(2 + param_blocks));
  w.f32(&header, 20, static_cast<float>(m.rate_hz));

  const std::size_t word = options.float_storage ? 4 : 2;
  std::string data(static_cast<std::size_t>(m.frame_count) * static_cast<std::size_t>(points) * 4 * word, '\0');
  for (int f = 0; f < m.frame_count; ++f)
    for (int i = 0; i < points; ++i) {
      const std::size_t k = m.at(f, i);
      const std::size_t o = k * 4 * word;
      const Eigen::Vector3d mm = m.position_m[k] * 1000.0;
      const double res_mm = m.residual_m[k] >= 0 ? m.residual_m[k] * 1000.0 : 0.0;
      if (options.float_storage) {
        if (!m.valid[k]) { w.f32(&data, o + 12, -1.0f); continue; }
        for (int c = 0; c < 3; ++c) w.f32(&data, o + 4 * static_cast<std::size_t>(c), static_cast<float>(mm[c]));
        w.f32(&data, o + 12, static_cast<float>(std::min(std::round(res_mm), 255.0)));
      } else {
        if (!m.valid[k]) { w.u16(&data, o + 6, 0xFFFF); continue; }
        for (int c = 0; c < 3; ++c)
          w.u16(&data, o + 2 * static_cast<std::size_t>(c),
                static_cast<std::uint16_t>(static_cast<std::int16_t>(std::clamp(std::lround(mm[c] / scale), -32768L, 32767L))));
        w.u16(&data, o + 6, static_cast<std::uint16_t>(std::min(std::lround(res_mm / scale), 255L)));
      }
    }
  std::string out = header + params + data;
  out.resize((out.size() + kBlock - 1) / kBlock * kBlock, '\0');
  return out;
}

}  // namespace mvalign
