// mvalignd's configuration: a TOML file, then `--set section.key=value` overrides, validated at
// start with messages that name the key. Every key, its type, default and meaning is in kKeys
// (daemon_config.cpp), which `mvalignd --print-config` prints as a commented TOML file.
#pragma once

#include <string>
#include <vector>

#include "core/status.hpp"

namespace mvalign::daemon {

struct DaemonConfig {
  // [inputs]
  std::vector<std::string> input_endpoints{"tcp://127.0.0.1:5601"};
  double stall_s = 1.0;
  // [outputs]
  std::string results_endpoint = "tcp://127.0.0.1:5701";
  std::string status_endpoint = "tcp://127.0.0.1:5702";
  std::string preview_endpoint = "tcp://127.0.0.1:5703";
  std::string control_endpoint = "tcp://127.0.0.1:5700";
  int send_hwm = 1000;
  // [camera]
  std::string calibration;          // a calibration file we read (intrinsics, maybe a pose)
  std::string calibration_name;     // camera in a multi-camera file
  int width_px = 0, height_px = 0;  // without a file
  double focal_px = 0;              // 0: estimated
  double video_rate_hz = 30;
  // [alignment]
  std::string reference;            // a mocap file: the reference performance; the mocap stream is then ignored
  int lag_frames = 60;
  double commit_smoothing_s = 0.75; // see OnlineAlignOptions
  double window_s = 10;
  int step_frames = 5;
  double window_wait_ms = 500;      // a window step slower than this stops holding due results back
  double acquire_s = 20;
  bool warp_lock = true;            // live mocap: once the warp runs straight, commit on its line (offset and drift)
  int sync_camera_channel = 0, sync_mocap_channel = 1;  // sync-box channels of the camera exposures and the mocap frames
  double camera_every_s = 5;
  double mocap_keep_s = 120;
  // [recording]
  bool record = true;
  std::string recording_dir = ".";
  std::string recording_path;       // explicit file; default recording_dir/mvalign-<time>.mcap
  bool record_video = false;        // video frames are big: off unless asked
  // [security]
  std::string curve_secret_key;     // Z85 (40 characters); set: the outputs are CURVE servers (mvalignd --curve-keypair)
  // [daemon]
  double status_period_s = 1.0;
  bool start_running = true;        // false: wait for a Start command
  std::string source_name = "mvalignd";
};

// Reads TOML text (empty: all defaults) and applies overrides "section.key=value" (TOML values).
Result<DaemonConfig> parse_config(const std::string& toml_text, const std::string& where, const std::vector<std::string>& overrides);
Status check_config(const DaemonConfig& config);
std::string describe_config(const DaemonConfig& config);  // as commented TOML

}  // namespace mvalign::daemon
