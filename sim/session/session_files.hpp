// A synthetic session as the files of a real one, so that `mvalign align` and any other tool
// can read it, with the ground truth beside them:
//   mocap.c3d, mocap.trc       the mocap performer's joints (as labelled points)
//   keypoints.csv, openpose/   the detector's output (OpenPose JSON, BODY_25, one file per frame)
//   camera.yml                 the camera at the first video frame (OpenCV YAML)
//   truth.csv                  per video frame: true mocap time and true 2D joints (alignment.csv layout)
//   truth_frames.csv           per video frame: timing, drops, duplicates and the true camera
//   oracle/alignment.csv       the mocap at the true time through the true camera: the best any
//                              alignment can do (`mvalign eval --truth truth.csv DIR/oracle`)
//   session.mcap               every stream and the ground truth as one recording
//   video.avi                  rendered frames (with `video`; with a sync box, its LED in a corner)
//   led_region.txt             where that LED is, X,Y,W,H [px] (with `video` and a sync box)
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "io/recording/session_recording.hpp"
#include "sim/session/session.hpp"

namespace mvalign::sim {

struct SessionFileOptions {
  bool openpose = true;
  bool recording = true;
  bool video = false;            // render video.avi (MJPG)
  bool video_in_recording = false;  // also put the rendered frames (JPEG) into session.mcap
  int jpeg_quality = 85;
};

// Every stream of the session as Envelope messages, in log-time order: mocap frames at the mocap
// rate, keypoint and truth frames per delivered video frame. Log times are on the session clock:
// the mocap clock, or for non-simultaneous pairings each performer's own timeline [ns].
std::vector<recording::RecordedMessage> session_messages(const Session& session);

Result<std::vector<std::filesystem::path>> write_session_files(const Session& session, const std::filesystem::path& dir,
                                                                const SessionFileOptions& options);

// Renders every delivered frame to an MJPG video file; `each_frame` (optional) gets the JPEG.
Status render_session_video(const Session& session, const std::filesystem::path& path,
                            const std::function<Status(std::size_t row, const std::vector<std::uint8_t>& jpeg)>& each_frame,
                            int jpeg_quality = 85);

}  // namespace mvalign::sim
