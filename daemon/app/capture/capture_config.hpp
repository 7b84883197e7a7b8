// mvalign-capture's settings: one table (core/settings.hpp) read from --config FILE and --set,
// printed by --print-config, like mvalignd's.
#pragma once

#include <string>
#include <vector>

#include "core/settings.hpp"
#include "io/capture/frame_encoder.hpp"
#include "io/capture/frame_source.hpp"

namespace mvalign::capture_app {

struct CaptureConfig {
  std::string source;                         // gst:PIPELINE, aravis:CAMERA, v4l2:/dev/videoN
  std::string publish = "tcp://127.0.0.1:5610";
  std::string camera_id = "cam0";             // the Envelope source and VideoFrame.camera_id
  capture::SourceOptions source_options;
  capture::EncodeOptions encode;
  std::string keep_all = "auto";              // "auto" (files keep all, cameras drop), "true", "false"
  double wait_subscriber_s = 10;              // keep-all: wait this long for a first subscriber
  int send_hwm = 30;                          // frames queued per subscriber
  int queue_frames = 4;                       // frames queued between grabbing and publishing
  double lost_after_s = 3;                    // a camera silent this long is reported lost and reopened
  double reopen_every_s = 1;                  // how often a lost camera is tried again
  double status_period_s = 1;
  std::string record;                         // MCAP file of every published frame and status; empty: none
  int max_frames = 0;                         // stop after this many frames; 0: at the end (files) or a signal
  double max_seconds = 0;                     // stop after this long; 0: no limit
  Status check() const;
};

SettingsTable settings_of(CaptureConfig* c);

}  // namespace mvalign::capture_app
