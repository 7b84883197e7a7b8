// mvalignd's configuration: a TOML file, then `--set section.key=value` overrides, through one
// settings table (core/settings.hpp): the daemon's own keys ([inputs], [outputs], [camera],
// [recording], [security], [daemon]) and the live aligner's options ([alignment], [sync],
// [offline], bound in align/options_table.cpp). `mvalignd --print-config` prints it as TOML.
// The daemon's keys are checked here, the aligner's by OnlineAlignOptions::check() once the
// camera is known (Daemon::create).
#pragma once

#include <string>
#include <vector>

#include "align/online/online_aligner.hpp"
#include "core/settings.hpp"
#include "core/status.hpp"

namespace mvalign::daemon {

struct DaemonConfig {
  // [inputs]
  std::vector<std::string> input_endpoints{"tcp://127.0.0.1:5601"};
  double stall_s = 1.0;
  std::string mocap_source, keypoints_source;  // the Envelope sources followed; empty: the first plausible one
  int max_message_bytes = 64 << 20;  // a larger input message drops its connection
  // [outputs]
  std::string results_endpoint = "tcp://127.0.0.1:5701";
  std::string status_endpoint = "tcp://127.0.0.1:5702";
  std::string preview_endpoint = "tcp://127.0.0.1:5703";
  std::string control_endpoint = "tcp://127.0.0.1:5700";
  // Results queued per subscriber before it misses some (a PUB drops them without a word). With
  // a queue of 3,250 a test subscriber on a loaded 2-core machine missed 20 consecutive results
  // of a 20 x replay that mvalignd had sent (a full queue is where ZeroMQ drops them); 20,000
  // results (about 730 B each) are 15 MB for a subscriber that stopped reading.
  int send_hwm = 20000;
  // [camera]
  std::string calibration;          // a calibration file we read (intrinsics, maybe a pose)
  std::string calibration_name;     // camera in a multi-camera file
  int width_px = 0, height_px = 0;  // without a file
  double focal_px = 0;              // 0: estimated
  // [alignment] beyond the aligner's options
  std::string reference;            // a mocap file: the reference performance; the mocap stream is then ignored
  double window_wait_ms = 500;      // a window step slower than this stops holding due results back
  // camera.video_rate_hz, [alignment], [sync], [offline]; acquisitions, window and camera steps
  // run on the daemon's worker threads.
  OnlineAlignOptions alignment = [] {
    OnlineAlignOptions o;
    o.external_steps = true;
    return o;
  }();
  // [recording]
  bool record = true;
  std::string recording_dir = ".";
  std::string recording_path;       // explicit file; default recording_dir/mvalign-<time>.mcap
  bool record_video = false;        // video frames are big: off unless asked
  // [security]
  std::string curve_secret_key;     // Z85 (40 characters); set: the outputs are CURVE servers (mvalignd --curve-keypair)
  std::string curve_key_file;       // or a key file (mode 0600) holding it
  std::vector<std::string> client_keys;   // Z85 public keys that may connect to the outputs (empty: any that knows ours)
  std::vector<std::string> control_keys;  // those that may also command (empty: every client that may connect)
  // [daemon]
  double status_period_s = 1.0;
  bool start_running = true;        // false: wait for a Start command
  std::string source_name = "mvalignd";
};

// Every key of the configuration, bound to the fields of `config`.
SettingsTable settings_of(DaemonConfig* config);
// A TOML file (empty path: the defaults), then the overrides; keys and types checked, and the
// daemon's own keys validated (check_config).
Result<DaemonConfig> read_config(const std::string& path, const std::vector<std::string>& overrides);
Status check_config(const DaemonConfig& config);  // the daemon's own keys
std::string describe_config(const DaemonConfig& config);  // as commented TOML

}  // namespace mvalign::daemon
