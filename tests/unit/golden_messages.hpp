// The messages behind tests/data/golden/*.mva. The Python tests (client/tests) decode the same
// files and check the same values, so both languages read one wire format.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/messages.hpp"

namespace mvalign::testing {

inline std::vector<std::pair<std::string, Message>> golden_messages() {
  std::vector<std::pair<std::string, Message>> out;
  auto header = [](std::uint64_t seq, const char* source) {
    return EnvelopeHeader{seq, 1'700'000'000'123'456'789LL, ClockSource::kHostMonotonic, source};
  };

  MocapFrame mocap;
  mocap.frame_number = 4242;
  mocap.rate_hz = 100;
  mocap.timecode = {10, 20, 30, 12, 1, false, 1, 2};
  mocap.device_t_ns = 42'420'000'000LL;
  mocap.latency_s = 0.0045;
  mocap.hardware_frame_number = 4300;
  mocap.subject = "taiji_master";
  for (int j = 0; j < kJointCount; ++j) {
    mocap.joint_in_world_m[static_cast<std::size_t>(j)] = {0.1f * j, -0.05f * j, 1.0f + 0.01f * j};
    mocap.occluded[static_cast<std::size_t>(j)] = (j == 2);
  }
  mocap.markers = {{{0.5f, 0.25f, 1.5f}, 0.0008f, false}, {{0, 0, 0}, -1.0f, true}};
  mocap.marker_names = {"LASI", "RASI"};
  out.emplace_back("mocap_frame", Message{header(1, "vicon0"), mocap});

  KeypointFrame kp;
  kp.video_frame_index = 900;
  kp.capture_t_ns = 30'000'000'000LL;
  kp.clock = ClockSource::kSyncBox;
  kp.detector = "openpose-body25";
  kp.camera_id = "cam0";
  kp.image_width = 1920;
  kp.image_height = 1080;
  DetectedPerson person;
  person.person_id = 3;
  for (int j = 0; j < kJointCount; ++j)
    person.keypoints[static_cast<std::size_t>(j)] = j == 5 ? Keypoint2{} : Keypoint2{100.0f + 10 * j, 200.0f + 5 * j, 0.5f + 0.03f * j};
  kp.persons = {person};
  out.emplace_back("keypoint_frame", Message{header(2, "detector0"), kp});

  VideoFrame video;
  video.index = 901;
  video.exposure_start_t_ns = 30'033'000'000LL;
  video.arrival_t_ns = 30'050'000'000LL;
  video.clock = ClockSource::kPtp;
  video.width = 4;
  video.height = 2;
  video.pixel_format = PixelFormat::kGray8;
  video.stride_bytes = 4;
  video.camera_id = "cam0";
  video.data = {0, 32, 64, 96, 128, 160, 192, 255};
  out.emplace_back("video_frame", Message{header(3, "cam0"), video});

  out.emplace_back("sync_event", Message{header(4, "syncbox"), SyncEvent{2, false, 123456, 987'654'321LL}});

  AlignmentResult r;
  r.video_frame_index = 900;
  r.mocap_time_s = 30.0125;
  r.state = ResultState::kCommitted;
  r.camera.calibration.intrinsics = {1920, 1080, 1500, 1500, 960, 540, {-0.1, 0.01, 0, 0, 0}};
  r.camera.calibration.cam_from_world.rotation = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
  r.camera.calibration.cam_from_world.translation = {0.25, 1.5, 4.0};
  r.camera.calibration.has_pose = true;
  r.camera.rotation_sd_deg = 0.3;
  r.camera.position_sd_m = 0.02;
  r.camera.focal_estimated = true;
  r.offset_px = {1.5f, -2.0f};
  for (int j = 0; j < kJointCount; ++j) {
    JointAlignment& a = r.joints[static_cast<std::size_t>(j)];
    a.projected_px = {500.0f + j, 300.0f + 2 * j};
    a.detected_px = {502.0f + j, 299.0f + 2 * j};
    a.residual_px = 2.25f;
    a.confidence = 0.9f;
    a.flags = j == 4 ? (kFilled | kSwapped) : kMeasured;
  }
  r.temporal_confidence = 0.95f;
  r.spatial_confidence = 0.8f;
  r.mean_residual_px = 7.5f;
  r.stage_times = {100, 200, 300, 400};
  out.emplace_back("alignment_result", Message{header(5, "mvalignd"), r});

  DaemonStatus s;
  s.state = DaemonState::kTracking;
  s.uptime_s = 3600.5;
  s.streams = {{"mocap", 100, 360000, 3, 1, 2, 4, 55, false}, {"keypoints", 30, 108000, 0, 0, 0, 0, 66, true}};
  s.latencies = {{"clean", 0.1f, 0.4f}, {"ingest_to_publish", 2.0f, 6.5f}};
  s.sync_confidence = 0.99f;
  s.camera_rotation_sd_deg = 0.25;
  s.camera_position_sd_m = 0.015;
  s.lag_frames = 30;
  s.recording = true;
  s.recording_path = "/tmp/session.mcap";
  s.message = "tracking";
  out.emplace_back("status", Message{header(6, "mvalignd"), s});

  out.emplace_back("control_request", Message{header(7, "client"), ControlRequest{77, ControlCommand::kLoadReference, "/data/ref.c3d"}});
  out.emplace_back("control_reply", Message{header(8, "mvalignd"), ControlReply{77, true, "loaded", DaemonState::kAcquiring}});
  out.emplace_back("heartbeat", Message{header(9, "mvalignd"), Heartbeat{1000}});
  TruthFrame truth;
  truth.video_frame_index = 1234;
  truth.video_time_s = 41.1;
  truth.mocap_time_s = 44.125;
  truth.camera.intrinsics = {1920, 1080, 1500, 1500, 960, 540, {-0.08, 0.02, 0, 0, 0}};
  truth.camera.cam_from_world.translation = {0.1, 1.2, 5.0};
  truth.camera.has_pose = true;
  for (int j = 0; j < kJointCount; ++j) {
    truth.joints_px[static_cast<std::size_t>(j)] = {900.0f + 10 * j, 300.0f + 20 * j, j == 4 ? 0.0f : 1.0f};
    truth.hidden[static_cast<std::size_t>(j)] = j == 7;
  }
  truth.dropped_before = 2;
  truth.duplicate = false;
  out.emplace_back("truth_frame", Message{header(10, "mvalign-sim"), truth});
  return out;
}

}  // namespace mvalign::testing
