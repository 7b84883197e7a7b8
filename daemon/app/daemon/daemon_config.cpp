#include "app/daemon/daemon_config.hpp"

#include "align/options_table.hpp"
#include "formats/settings_file.hpp"
#include "io/transport/curve_keys.hpp"

namespace mvalign::daemon {

SettingsTable settings_of(DaemonConfig* c) {
  SettingsTable t;
  t.add("inputs.endpoints", &c->input_endpoints, "ZeroMQ publishers to subscribe to: [topic, Envelope] messages (mvalign-sim replay, bridges)");
  t.add("inputs.stall_s", &c->stall_s, "a stream silent this long is reported stalled; the keypoints' stall commits what is pending", "s");
  t.add("inputs.mocap_source", &c->mocap_source, "the Envelope source whose mocap is aligned; empty: the first that sends a plausible frame (others are refused while it is live)");
  t.add("inputs.keypoints_source", &c->keypoints_source, "the Envelope source whose keypoints are aligned; empty: as for the mocap");
  t.add("inputs.max_message_bytes", &c->max_message_bytes, "a larger input message is refused (ZeroMQ drops its connection; the publisher reconnects)", "bytes");
  t.add("outputs.results", &c->results_endpoint, "PUB: an AlignmentResult per video frame");
  t.add("outputs.status", &c->status_endpoint, "PUB: Status every daemon.status_period_s");
  t.add("outputs.preview", &c->preview_endpoint, "PUB: the latest video frame (slow subscribers skip frames)");
  t.add("outputs.control", &c->control_endpoint, "ROUTER: ControlRequest in, ControlReply out");
  t.add("outputs.send_hwm", &c->send_hwm, "messages queued per subscriber before it misses some");
  t.add("camera.calibration", &c->calibration, "calibration file (OpenCV YAML, TOML, Qualisys, Panoptic): intrinsics, maybe a starting pose");
  t.add("camera.name", &c->calibration_name, "which camera of a multi-camera calibration file");
  t.add("camera.width_px", &c->width_px, "image width without a calibration file", "px");
  t.add("camera.height_px", &c->height_px, "image height without a calibration file", "px");
  t.add("camera.focal_px", &c->focal_px, "focal length without a calibration file; 0: estimated", "px");
  t.add("camera.video_rate_hz", &c->alignment.video_rate_hz, "video frame rate", "Hz");
  t.add("alignment.reference", &c->reference, "a mocap file (C3D, BVH, TRC, CSV) as the reference performance; the mocap stream is then ignored");
  t.add("alignment.window_wait_ms", &c->window_wait_ms, "a window step that takes longer (an overloaded machine) no longer holds results back: they go out on the predicted warp", "ms");
  bind_online_options(&t, &c->alignment);
  t.add("recording.enabled", &c->record, "record every input and output to MCAP");
  t.add("recording.directory", &c->recording_dir, "where recordings go (mvalign-<date>-<time>.mcap)");
  t.add("recording.path", &c->recording_path, "an explicit recording file instead");
  t.add("recording.video", &c->record_video, "also record video frames (large)");
  t.add("security.curve_secret_key", &c->curve_secret_key, "Z85 secret key: results, status, preview and control become CURVE servers (mvalignd --curve-keypair makes one)");
  t.add("security.curve_key_file", &c->curve_key_file, "or a key file holding it (mvalignd --curve-keypair FILE; refused when its group or others can read it)");
  t.add("security.client_keys", &c->client_keys, "Z85 public keys of the clients that may connect to the outputs and control; empty: any client that knows our public key");
  t.add("security.control_keys", &c->control_keys, "Z85 public keys that may also send commands (start, stop, reset, reference, recording); empty: every client that may connect");
  t.add("daemon.status_period_s", &c->status_period_s, "Status period", "s");
  t.add("daemon.start_running", &c->start_running, "false: wait for a Start command");
  t.add("daemon.source", &c->source_name, "the Envelope source of what mvalignd sends");
  return t;
}

Result<DaemonConfig> read_config(const std::string& path, const std::vector<std::string>& overrides) {
  DaemonConfig c;
  MVALIGN_RETURN_IF_ERROR(apply_settings(settings_of(&c), path, overrides));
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
  if (c.width_px < 0 || c.height_px < 0 || c.focal_px < 0) return invalid_argument("camera.width_px, camera.height_px and camera.focal_px must be >= 0");
  if (!(c.window_wait_ms >= 0)) return invalid_argument("alignment.window_wait_ms must be >= 0");
  if (!(c.max_message_bytes >= 1024)) return invalid_argument("inputs.max_message_bytes must be >= 1024");
  if (!c.curve_secret_key.empty() && !transport::is_z85_key(c.curve_secret_key))
    return invalid_argument("security.curve_secret_key must be 40 Z85 characters (mvalignd --curve-keypair makes a pair)");
  if (!c.curve_secret_key.empty() && !c.curve_key_file.empty())
    return invalid_argument("security.curve_secret_key and security.curve_key_file: give one of them");
  for (const auto& [name, keys] : {std::pair<const char*, const std::vector<std::string>*>{"security.client_keys", &c.client_keys}, {"security.control_keys", &c.control_keys}}) {
    if (!keys->empty() && c.curve_secret_key.empty() && c.curve_key_file.empty())
      return invalid_argument(std::string(name) + ": needs CURVE on (security.curve_key_file or security.curve_secret_key)");
    for (const std::string& k : *keys)
      if (!transport::is_z85_key(k)) return invalid_argument(std::string(name) + ": '" + k + "' is not a public key of 40 Z85 characters");
  }
  if (!(c.status_period_s >= 0.05)) return invalid_argument("daemon.status_period_s must be >= 0.05");
  return Status::ok();
}

std::string describe_config(const DaemonConfig& c) {
  DaemonConfig copy = c;
  return settings_of(&copy).describe("mvalignd configuration");
}

}  // namespace mvalign::daemon
