#include "app/daemon/daemon_config.hpp"

#include <string_view>

#include "align/options_table.hpp"
#include "formats/settings_file.hpp"

namespace mvalign::daemon {

SettingsTable settings_of(DaemonConfig* c) {
  SettingsTable t;
  t.add("inputs.endpoints", &c->input_endpoints, "ZeroMQ publishers to subscribe to: [topic, Envelope] messages (mvalign-sim replay, bridges)");
  t.add("inputs.stall_s", &c->stall_s, "a stream silent this long is reported stalled; the keypoints' stall commits what is pending", "s");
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
  if (!c.curve_secret_key.empty()) {
    constexpr std::string_view kZ85 = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
    if (c.curve_secret_key.size() != 40 || c.curve_secret_key.find_first_not_of(kZ85) != std::string::npos)
      return invalid_argument("security.curve_secret_key must be 40 Z85 characters (mvalignd --curve-keypair makes a pair)");
  }
  if (!(c.status_period_s >= 0.05)) return invalid_argument("daemon.status_period_s must be >= 0.05");
  return Status::ok();
}

std::string describe_config(const DaemonConfig& c) {
  DaemonConfig copy = c;
  return settings_of(&copy).describe("mvalignd configuration");
}

}  // namespace mvalign::daemon
