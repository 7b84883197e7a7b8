#include "app/daemon/daemon_config.hpp"

#include <string_view>

#include <cmath>
#include <cstdio>
#include <functional>

#include "formats/text/toml.hpp"

namespace mvalign::daemon {
namespace {

enum class Type { kString, kNumber, kInteger, kBool, kStrings };

struct Key {
  const char* name;   // section.key
  Type type;
  const char* help;
  std::function<void(DaemonConfig&, const json::Value&)> set;
  std::function<std::string(const DaemonConfig&)> show;
};

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return out + "\"";
}
std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

#define STRING_KEY(name, field, help) \
  {name, Type::kString, help, [](DaemonConfig& c, const json::Value& v) { c.field = v.string(); }, [](const DaemonConfig& c) { return quoted(c.field); }}
#define NUMBER_KEY(name, field, help) \
  {name, Type::kNumber, help, [](DaemonConfig& c, const json::Value& v) { c.field = v.number(); }, [](const DaemonConfig& c) { return number(c.field); }}
#define INT_KEY(name, field, help)                                                                      \
  {name, Type::kInteger, help, [](DaemonConfig& c, const json::Value& v) { c.field = static_cast<int>(v.number()); }, \
   [](const DaemonConfig& c) { return std::to_string(c.field); }}
#define BOOL_KEY(name, field, help) \
  {name, Type::kBool, help, [](DaemonConfig& c, const json::Value& v) { c.field = v.boolean(); }, [](const DaemonConfig& c) { return std::string(c.field ? "true" : "false"); }}

const std::vector<Key>& keys() {
  static const std::vector<Key> k = {
      {"inputs.endpoints", Type::kStrings, "ZeroMQ publishers to subscribe to: [topic, Envelope] messages (mvalign-sim replay, bridges)",
       [](DaemonConfig& c, const json::Value& v) {
         c.input_endpoints.clear();
         for (const json::Value& e : v.array()) c.input_endpoints.push_back(e.string());
       },
       [](const DaemonConfig& c) {
         std::string s = "[";
         for (std::size_t i = 0; i < c.input_endpoints.size(); ++i) s += (i ? ", " : "") + quoted(c.input_endpoints[i]);
         return s + "]";
       }},
      NUMBER_KEY("inputs.stall_s", stall_s, "a stream silent this long is reported stalled; the keypoints' stall commits what is pending [s]"),
      STRING_KEY("outputs.results", results_endpoint, "PUB: an AlignmentResult per video frame"),
      STRING_KEY("outputs.status", status_endpoint, "PUB: Status every daemon.status_period_s"),
      STRING_KEY("outputs.preview", preview_endpoint, "PUB: the latest video frame (slow subscribers skip frames)"),
      STRING_KEY("outputs.control", control_endpoint, "ROUTER: ControlRequest in, ControlReply out"),
      INT_KEY("outputs.send_hwm", send_hwm, "messages queued per subscriber before it misses some"),
      STRING_KEY("camera.calibration", calibration, "calibration file (OpenCV YAML, TOML, Qualisys, Panoptic): intrinsics, maybe a starting pose"),
      STRING_KEY("camera.name", calibration_name, "which camera of a multi-camera calibration file"),
      INT_KEY("camera.width_px", width_px, "image width without a calibration file [px]"),
      INT_KEY("camera.height_px", height_px, "image height without a calibration file [px]"),
      NUMBER_KEY("camera.focal_px", focal_px, "focal length without a calibration file [px]; 0: estimated"),
      NUMBER_KEY("camera.video_rate_hz", video_rate_hz, "video frame rate [Hz]"),
      STRING_KEY("alignment.reference", reference, "a mocap file (C3D, BVH, TRC, CSV) as the reference performance; the mocap stream is then ignored"),
      INT_KEY("alignment.lag_frames", lag_frames, "committed results trail the newest video frame by this: the latency [video frames]"),
      NUMBER_KEY("alignment.commit_smoothing_s", commit_smoothing_s, "a result's warp is the mean of the committed warp over +- this around its frame, within the lag (at most half of it) [s]"),
      NUMBER_KEY("alignment.window_s", window_s, "sliding CTW window [s]"),
      INT_KEY("alignment.step_frames", step_frames, "a CTW step every this many video frames"),
      NUMBER_KEY("alignment.window_wait_ms", window_wait_ms, "a window step that takes longer (an overloaded machine) no longer holds results back: they go out on the predicted warp [ms]"),
      NUMBER_KEY("alignment.acquire_s", acquire_s, "video before the first alignment [s]"),
      BOOL_KEY("alignment.warp_lock", warp_lock, "live mocap of the performance in the video: once the warp runs straight, frames are committed on its line (offset and clock drift) until the window estimates leave it"),
      INT_KEY("sync.camera_channel", sync_camera_channel, "the sync box's channel of the camera exposures (counter = the keypoint frames' frame number)"),
      INT_KEY("sync.mocap_channel", sync_mocap_channel, "the sync box's channel of the mocap frames (counter = the mocap frame number)"),
      NUMBER_KEY("alignment.camera_every_s", camera_every_s, "camera refresh period [s]"),
      NUMBER_KEY("alignment.mocap_keep_s", mocap_keep_s, "live mocap kept in memory [s]"),
      BOOL_KEY("recording.enabled", record, "record every input and output to MCAP"),
      STRING_KEY("recording.directory", recording_dir, "where recordings go (mvalign-<date>-<time>.mcap)"),
      STRING_KEY("recording.path", recording_path, "an explicit recording file instead"),
      BOOL_KEY("recording.video", record_video, "also record video frames (large)"),
      STRING_KEY("security.curve_secret_key", curve_secret_key, "Z85 secret key: results, status, preview and control become CURVE servers (mvalignd --curve-keypair makes one)"),
      NUMBER_KEY("daemon.status_period_s", status_period_s, "Status period [s]"),
      BOOL_KEY("daemon.start_running", start_running, "false: wait for a Start command"),
      STRING_KEY("daemon.source", source_name, "the Envelope source of what mvalignd sends"),
  };
  return k;
}

const Key* find_key(const std::string& name) {
  for (const Key& k : keys())
    if (name == k.name) return &k;
  return nullptr;
}

Status apply(DaemonConfig& c, const std::string& name, const json::Value& v, const std::string& where) {
  const Key* k = find_key(name);
  if (!k) return invalid_argument(where + ": unknown key '" + name + "' (mvalignd --print-config lists them)");
  auto wrong = [&](const char* want) { return invalid_argument(where + ": " + name + " must be " + want); };
  switch (k->type) {
    case Type::kString: if (!v.is_string()) return wrong("a string"); break;
    case Type::kNumber: if (!v.is_number()) return wrong("a number"); break;
    case Type::kInteger:
      if (!v.is_number() || v.number() != std::floor(v.number()) || std::abs(v.number()) > 1e9) return wrong("an integer");
      break;
    case Type::kBool: if (v.type() != json::Value::Type::kBool) return wrong("true or false"); break;
    case Type::kStrings:
      if (!v.is_array()) return wrong("an array of strings");
      for (const json::Value& e : v.array())
        if (!e.is_string()) return wrong("an array of strings");
      break;
  }
  k->set(c, v);
  return Status::ok();
}

Status apply_table(DaemonConfig& c, const json::Value& table, const std::string& prefix, const std::string& where) {
  for (const auto& [key, value] : table.members()) {
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    if (value.is_object()) {
      MVALIGN_RETURN_IF_ERROR(apply_table(c, value, name, where));
    } else {
      MVALIGN_RETURN_IF_ERROR(apply(c, name, value, where));
    }
  }
  return Status::ok();
}

}  // namespace

Result<DaemonConfig> parse_config(const std::string& text, const std::string& where, const std::vector<std::string>& overrides) {
  DaemonConfig c;
  Result<json::Value> doc = toml::parse(text);
  if (!doc) return Status(ErrorCode::kParse, where + ": " + doc.status().message());
  MVALIGN_RETURN_IF_ERROR(apply_table(c, *doc, "", where));
  for (const std::string& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0) return invalid_argument("--set " + o + ": expected section.key=value");
    const std::string name = o.substr(0, eq);
    std::string value = o.substr(eq + 1);
    // Bare words are strings, as a shell user would write them.
    Result<json::Value> v = toml::parse("v = " + value);
    if (!v) v = toml::parse("v = " + quoted(value));
    if (!v) return invalid_argument("--set " + o + ": " + v.status().message());
    MVALIGN_RETURN_IF_ERROR(apply(c, name, *v->find("v"), "--set"));
  }
  MVALIGN_RETURN_IF_ERROR(check_config(c));
  return c;
}

Status check_config(const DaemonConfig& c) {
  if (c.input_endpoints.empty()) return invalid_argument("inputs.endpoints: at least one endpoint");
  for (const std::string& e : c.input_endpoints)
    if (e.find("://") == std::string::npos) return invalid_argument("inputs.endpoints: '" + e + "' is not a ZeroMQ endpoint (tcp://host:port, ipc://path)");
  for (const auto& [name, e] : {std::pair<const char*, const std::string*>{"outputs.results", &c.results_endpoint},
                                {"outputs.status", &c.status_endpoint}, {"outputs.preview", &c.preview_endpoint},
                                {"outputs.control", &c.control_endpoint}})
    if (e->find("://") == std::string::npos) return invalid_argument(std::string(name) + ": '" + *e + "' is not a ZeroMQ endpoint");
  if (!(c.stall_s > 0)) return invalid_argument("inputs.stall_s must be > 0");
  if (c.send_hwm < 1) return invalid_argument("outputs.send_hwm must be >= 1");
  if (c.calibration.empty() && (c.width_px <= 0 || c.height_px <= 0))
    return invalid_argument("camera: give camera.calibration, or camera.width_px and camera.height_px");
  if (!(c.video_rate_hz > 0 && c.video_rate_hz <= 1000)) return invalid_argument("camera.video_rate_hz must be in (0, 1000]");
  if (c.focal_px < 0) return invalid_argument("camera.focal_px must be >= 0");
  if (c.lag_frames < 1) return invalid_argument("alignment.lag_frames must be >= 1");
  if (!(c.window_s > 1)) return invalid_argument("alignment.window_s must be > 1");
  if (c.lag_frames * 2 > c.window_s * c.video_rate_hz) return invalid_argument("alignment.window_s must span at least twice alignment.lag_frames");
  if (c.step_frames < 1) return invalid_argument("alignment.step_frames must be >= 1");
  if (!(c.window_wait_ms >= 0)) return invalid_argument("alignment.window_wait_ms must be >= 0");
  if (!(c.acquire_s >= 2)) return invalid_argument("alignment.acquire_s must be >= 2");
  for (const auto& [name, channel] : {std::pair<const char*, int>{"sync.camera_channel", c.sync_camera_channel}, {"sync.mocap_channel", c.sync_mocap_channel}})
    if (channel < 0 || channel > 255) return invalid_argument(std::string(name) + " must be in [0, 255]");
  if (c.sync_camera_channel == c.sync_mocap_channel) return invalid_argument("sync.camera_channel and sync.mocap_channel must differ");
  if (!(c.camera_every_s > 0)) return invalid_argument("alignment.camera_every_s must be > 0");
  if (!(c.commit_smoothing_s >= 0 && c.commit_smoothing_s <= 10)) return invalid_argument("alignment.commit_smoothing_s must be in [0, 10] s");
  if (!(c.mocap_keep_s >= 2 * c.window_s)) return invalid_argument("alignment.mocap_keep_s must be at least twice alignment.window_s");
  if (!c.curve_secret_key.empty()) {
    constexpr std::string_view kZ85 = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
    if (c.curve_secret_key.size() != 40 || c.curve_secret_key.find_first_not_of(kZ85) != std::string::npos)
      return invalid_argument("security.curve_secret_key must be 40 Z85 characters (mvalignd --curve-keypair makes a pair)");
  }
  if (!(c.status_period_s >= 0.05)) return invalid_argument("daemon.status_period_s must be >= 0.05");
  return Status::ok();
}

std::string describe_config(const DaemonConfig& c) {
  std::string out = "# mvalignd configuration (every key, with its current value)\n";
  std::string section;
  for (const Key& k : keys()) {
    const std::string name = k.name;
    const std::string sec = name.substr(0, name.find('.')), key = name.substr(name.find('.') + 1);
    if (sec != section) {
      out += "\n[" + sec + "]\n";
      section = sec;
    }
    out += "# " + std::string(k.help) + "\n" + key + " = " + k.show(c) + "\n";
  }
  return out;
}

}  // namespace mvalign::daemon
