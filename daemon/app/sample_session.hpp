// The built-in session, so that a first run needs no data: the simulator's default session
// (sim/session): the 24-form Taiji routine (about 5 minutes) captured at 100 Hz and filmed at
// 30 fps by a 1080p camera, with CPM-like detections and the full ground truth.
// sample_performance() is a 10 s standing Taiji opening for small tests.
#pragma once

#include <filesystem>
#include <vector>

#include "core/camera.hpp"
#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign::app {

MocapSequence sample_performance(double duration_s = 10.0, double rate_hz = 100.0);
CameraCalibration sample_camera();

struct SampleOptions {
  double duration_s = 300;  // the routine at tempo 1 [s]
  bool video = false;       // render video.avi
};

// Writes the session's files (sim/session/session_files.hpp: mocap.c3d, keypoints.csv,
// camera.yml, truth.csv, session.mcap, ...) into `dir`.
Result<std::vector<std::filesystem::path>> write_sample_session(const std::filesystem::path& dir, const SampleOptions& options = {});

}  // namespace mvalign::app
