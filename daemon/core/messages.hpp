// Plain structs for everything that crosses the wire (proto/mvalign.fbs). The estimator is fed
// these (feed(const MocapFrame&)), the I/O layer converts them to and from FlatBuffers, and the
// simulator drives the same API. Field meanings and units are documented in the schema.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/camera.hpp"
#include "core/joints.hpp"
#include "core/sequence.hpp"

namespace mvalign {

enum class ClockSource : std::uint8_t { kUnknown = 0, kHostMonotonic, kHostRealtime, kSyncBox, kDevice, kPtp, kSimulated, kMediaTime };

struct Timecode {
  std::uint8_t hours = 0, minutes = 0, seconds = 0, frames = 0;
  std::uint32_t sub_frame = 0;
  bool field_flag = false;
  std::uint8_t standard = 0;
  std::uint32_t sub_frames_per_frame = 0;
  bool operator==(const Timecode&) const = default;
};

struct MarkerSample {
  Eigen::Vector3f position_m = Eigen::Vector3f::Zero();
  float residual_m = -1;
  bool occluded = true;
  bool operator==(const MarkerSample&) const = default;
};

struct MocapFrame {
  std::int64_t frame_number = 0;
  double rate_hz = 0;
  Timecode timecode;
  std::int64_t device_t_ns = 0;
  double latency_s = 0;
  std::int64_t hardware_frame_number = 0;
  std::string subject;
  std::array<Eigen::Vector3f, kJointCount> joint_in_world_m = zero_per_joint<Eigen::Vector3f>();
  std::array<bool, kJointCount> occluded{};
  std::vector<MarkerSample> markers;
  std::vector<std::string> marker_names;
  bool operator==(const MocapFrame&) const = default;
};

struct DetectedPerson {
  std::int32_t person_id = -1;
  std::array<Keypoint2, kJointCount> keypoints{};
};

struct KeypointFrame {
  std::int64_t video_frame_index = 0;
  std::int64_t capture_t_ns = 0;
  ClockSource clock = ClockSource::kUnknown;
  std::string detector;
  std::string camera_id;
  std::vector<DetectedPerson> persons;
  std::uint32_t image_width = 0, image_height = 0;
  float led_level = -1;  // the sync box LED's region, mean brightness (0-255); negative: not measured
};

enum class PixelFormat : std::uint8_t {
  kUnknown = 0, kGray8, kRgb8, kBgr8, kYuyv, kUyvy, kNv12, kI420,
  kBayerRggb8, kBayerBggr8, kBayerGrbg8, kBayerGbrg8, kJpeg, kH264
};

struct VideoFrame {
  std::int64_t index = 0;
  std::optional<std::int64_t> exposure_start_t_ns;
  std::int64_t arrival_t_ns = 0;
  ClockSource clock = ClockSource::kUnknown;
  std::uint32_t width = 0, height = 0;
  PixelFormat pixel_format = PixelFormat::kUnknown;
  std::uint32_t stride_bytes = 0;
  std::string camera_id;
  std::vector<std::uint8_t> data;
  std::int64_t device_frame_id = -1;     // the source's own frame number; -1 none
  std::uint32_t dropped_before = 0;      // lost just before this one (a gap in device_frame_id)
  std::uint64_t source_dropped = 0;      // lost so far before the host had them
  std::uint64_t capture_dropped = 0;     // skipped so far by the capture process
  ClockSource arrival_clock = ClockSource::kUnknown;  // of arrival_t_ns when not `clock`
  std::uint32_t full_width = 0, full_height = 0;      // before a preview downscale; 0: width x height
};

struct SyncEvent {
  std::uint8_t channel = 0;
  bool rising = true;
  std::uint64_t counter = 0;
  std::int64_t t_ns = 0;                  // the box's clock [ns]
  std::int64_t host_t_ns = 0;             // the same instant on host_clock [ns]
  std::int64_t host_uncertainty_ns = -1;  // of host_t_ns; -1: no clock model yet
  ClockSource host_clock = ClockSource::kUnknown;
  std::uint32_t box_id = 0;
};

enum JointFlags : std::uint8_t { kMeasured = 1, kFilled = 2, kSwapped = 4, kRejected = 8 };

struct JointAlignment {
  Eigen::Vector2f projected_px = Eigen::Vector2f::Zero();
  Eigen::Vector2f detected_px = Eigen::Vector2f::Zero();
  float residual_px = -1;
  float confidence = 0;
  std::uint8_t flags = 0;
};

enum class ResultState : std::uint8_t { kAcquiring = 0, kProvisional, kCommitted };

struct StageTimes {
  std::int64_t received_t_ns = 0, cleaned_t_ns = 0, aligned_t_ns = 0, published_t_ns = 0;
};

struct CameraEstimate {
  CameraCalibration calibration;
  double rotation_sd_deg = -1;
  double position_sd_m = -1;
  bool focal_estimated = false;
};

struct AlignmentResult {
  std::int64_t video_frame_index = 0;
  double mocap_time_s = 0;
  ResultState state = ResultState::kAcquiring;
  CameraEstimate camera;
  Eigen::Vector2f offset_px = Eigen::Vector2f::Zero();
  std::array<JointAlignment, kJointCount> joints{};
  float temporal_confidence = 0, spatial_confidence = 0;
  float mean_residual_px = 0;
  StageTimes stage_times;
};

struct StreamStats {
  std::string name;
  float rate_hz = 0;
  std::uint64_t received = 0, dropped = 0, reordered = 0, duplicated = 0, rejected = 0;
  std::int64_t last_t_ns = 0;
  bool stalled = false;
};

struct StageLatency {
  std::string name;
  float p50_ms = 0, p99_ms = 0;
};

enum class DaemonState : std::uint8_t { kIdle = 0, kAcquiring, kTracking, kRelocalising, kStopped };

struct DaemonStatus {
  DaemonState state = DaemonState::kIdle;
  double uptime_s = 0;
  std::vector<StreamStats> streams;
  std::vector<StageLatency> latencies;
  float sync_confidence = 0;
  double camera_rotation_sd_deg = -1, camera_position_sd_m = -1;
  std::int32_t lag_frames = 0;
  bool recording = false;
  std::string recording_path;
  std::string message;
};

enum class ControlCommand : std::uint8_t { kStateQuery = 0, kStart, kStop, kReset, kLoadReference, kRecordingStart, kRecordingStop };

struct ControlRequest {
  std::uint64_t request_id = 0;
  ControlCommand command = ControlCommand::kStateQuery;
  std::string argument;
};

struct ControlReply {
  std::uint64_t request_id = 0;
  bool ok = false;
  std::string message;
  DaemonState state = DaemonState::kIdle;
};

struct Heartbeat {
  std::uint32_t period_ms = 0;
};

struct TruthFrame {
  std::int64_t video_frame_index = 0;
  double video_time_s = 0;
  double mocap_time_s = 0;
  CameraCalibration camera;
  std::array<Keypoint2, kJointCount> joints_px{};
  std::array<bool, kJointCount> hidden{};
  std::uint32_t dropped_before = 0;
  bool duplicate = false;
};

using Payload = std::variant<MocapFrame, KeypointFrame, VideoFrame, SyncEvent, AlignmentResult,
                             DaemonStatus, ControlRequest, ControlReply, Heartbeat, TruthFrame>;

struct EnvelopeHeader {
  std::uint64_t seq = 0;
  std::int64_t t_ns = 0;
  ClockSource clock = ClockSource::kUnknown;
  std::string source;
};

struct Message {
  EnvelopeHeader header;
  Payload payload;
};

}  // namespace mvalign
