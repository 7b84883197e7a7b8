#include "sim/session/session_files.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <tuple>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "formats/c3d.hpp"
#include "formats/calibration.hpp"
#include "formats/file_bytes.hpp"
#include "formats/joint_table.hpp"
#include "formats/keypoints_csv.hpp"
#include "formats/openpose_json.hpp"
#include "formats/trc.hpp"
#include "io/wire/envelope_codec.hpp"
#include "sim/render/renderer.hpp"
#include "sim/session/sync_box_bytes.hpp"

extern "C" {
#include "core/sb_led_code.h"
}

namespace mvalign::sim {
namespace {

constexpr std::int64_t kSessionOriginNs = 1'000'000'000;  // session clock at t = 0 (keeps times positive)

std::int64_t to_ns(double t_s) { return kSessionOriginNs + static_cast<std::int64_t>(std::llround(t_s * 1e9)); }

std::array<Keypoint2, kJointCount> row_keypoints(const KeypointSequence& k, int row) {
  std::array<Keypoint2, kJointCount> out;
  for (int j = 0; j < kJointCount; ++j) out[static_cast<std::size_t>(j)] = k.keypoints[KeypointSequence::at(row, joint_at(j))];
  return out;
}

recording::RecordedMessage envelope(const char* topic, std::int64_t log_ns, std::uint64_t seq, const char* source, Payload payload) {
  Message m{{seq, log_ns, ClockSource::kSimulated, source}, std::move(payload)};
  return {topic, static_cast<std::uint64_t>(log_ns), wire::encode(m)};
}

// Where each phase of the score (a Taiji form, a clip of a chain) starts and ends for each
// performer: mocap on the mocap file's clock, video on the video performer's (truth_frames.csv's
// video_time_s), so that an evaluation can score the warp at motion boundaries.
std::string phases_csv(const Session& s) {
  std::string out = "performer,phase,key,form,repetition,start_s,end_s\n";
  char b[160];
  for (const auto& [name, perf, shift] : {std::tuple{"mocap", &s.mocap, s.mocap_from_s}, std::tuple{"video", &s.video, 0.0}})
    for (std::size_t p = 0; p < perf->score.size(); ++p) {
      std::snprintf(b, sizeof b, "%s,%zu,%d,%d,%d,%.6f,%.6f\n", name, p, perf->score[p].key, perf->score[p].form, perf->score[p].repetition,
                    perf->phase_start_s[p] - shift, perf->phase_start_s[p + 1] - shift);
      out += b;
    }
  return out;
}

std::string truth_frames_csv(const Session& s) {
  std::string out = "video_frame,capture,video_time_s,stamp_ns,mocap_time_s,dropped_before,duplicate,fx_px,fy_px,qw,qx,qy,qz,tx_m,ty_m,tz_m\n";
  char b[320];
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const DeliveredFrame& f = s.frames[i];
    const CameraCalibration& c = s.camera_per_frame[i];
    const Eigen::Quaterniond& q = c.cam_from_world.rotation;
    const Eigen::Vector3d& t = c.cam_from_world.translation;
    std::snprintf(b, sizeof b, "%lld,%lld,%.6f,%lld,%.6f,%u,%d,%.3f,%.3f,%.9f,%.9f,%.9f,%.9f,%.6f,%.6f,%.6f\n",
                  static_cast<long long>(f.index), static_cast<long long>(f.capture), f.true_time_s, static_cast<long long>(f.stamp_ns),
                  s.true_mocap_time_s[i], f.dropped_before, f.duplicate ? 1 : 0, c.intrinsics.fx_px, c.intrinsics.fy_px, q.w(), q.x(),
                  q.y(), q.z(), t.x(), t.y(), t.z());
    out += b;
  }
  return out;
}

// The mocap joints at the true mocap time of each video frame through the true camera: the best
// any alignment can do (for other takes and performers, it keeps their pose differences).
JointTable oracle_table(const Session& s) {
  JointTable t;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    std::array<Eigen::Vector3d, kJointCount> joints;
    const bool all = joints_at(s.mocap.mocap, s.true_mocap_time_s[i], &joints);
    std::array<Eigen::Vector2d, kJointCount> px;
    for (int j = 0; j < kJointCount; ++j) {
      Eigen::Vector2d p;
      px[static_cast<std::size_t>(j)] = all && project(s.camera_per_frame[i], joints[static_cast<std::size_t>(j)], &p)
                                            ? p : Eigen::Vector2d(std::nan(""), std::nan(""));
    }
    t.video_frame.push_back(s.frames[i].index);
    t.mocap_time_s.push_back(s.true_mocap_time_s[i]);
    t.joints.push_back(px);
  }
  return t;
}

// The sync box's clock: its own origin, 20 ppm fast, at microsecond resolution [ns].
constexpr double kBoxOriginS = 41.25, kBoxRate = 1 + 20e-6;
std::int64_t sync_box_ns(double mocap_timeline_s) {
  const double t = (mocap_timeline_s + kBoxOriginS) * kBoxRate;
  return static_cast<std::int64_t>(std::llround(t * 1e6)) * 1000;
}

// The host's clock model of the box, simulated: the session's log clock (the mocap timeline's),
// with the slow wander of a model fitted to pings (+-40 us, well inside its stated 60 us).
std::int64_t host_of_box_ns(std::int64_t box_ns) {
  const double t_s = static_cast<double>(box_ns) * 1e-9 / kBoxRate - kBoxOriginS;
  return to_ns(t_s) + static_cast<std::int64_t>(std::llround(40e3 * std::sin(t_s / 37.0)));
}

// The box counts from its own start, a while before the session: its counters are not the
// streams' frame numbers (the daemon learns the difference: sync.camera_offset, sync.mocap_offset).
constexpr std::int64_t kBoxCameraCounterLead = 1000, kBoxMocapCounterLead = 241;

std::int64_t camera_pulse(const DeliveredFrame& d) { return d.capture + kBoxCameraCounterLead; }

SyncEvent sync_edge(std::uint8_t channel, std::int64_t counter, double mocap_timeline_s) {
  return SyncEvent{channel, true, static_cast<std::uint64_t>(counter), sync_box_ns(mocap_timeline_s)};
}

// Where the rendered video shows the box's LED [px]: a 24 px square near the top right corner.
cv::Rect sim_led_region(int width_px, int height_px) { return {std::max(0, width_px - 84), std::min(20, height_px / 4), 24, 24}; }

// The box's LED as the camera sees it: the frame code's bit at each pulse (the firmware's own
// generator), off 35 and on 190 of 255 with sensor noise, and 2 % of frames where something
// hides the LED. Pulses come in order.
class SimLed {
 public:
  static constexpr float kOff = 35, kOn = 190;
  explicit SimLed(std::uint32_t seed) : rng_(seed) {}
  bool lit(std::int64_t pulse) {
    for (; at_ < pulse; ++at_) state_ = sb_led_code_step(state_);
    return sb_led_code_bit_of_state(state_) != 0;
  }
  // As a detector would measure it (led_level).
  float level(std::int64_t pulse) {
    const bool on = lit(pulse);
    std::normal_distribution<float> noise(0.f, 6.f);
    std::uniform_real_distribution<float> uniform(0.f, 1.f);
    if (uniform(rng_) < 0.02f) return 20.f + 200.f * uniform(rng_);
    return (on ? kOn : kOff) + noise(rng_);
  }

 private:
  std::mt19937 rng_;
  std::uint16_t state_ = sb_led_code_state(0);
  std::int64_t at_ = 0;
};

}  // namespace

std::vector<recording::RecordedMessage> session_messages(const Session& s) {
  std::vector<recording::RecordedMessage> out;
  const MocapSequence& m = s.mocap.mocap;
  const bool sync = s.options.sync_box;
  std::vector<PlannedEdge> edges;  // one stream, numbered in time order
  out.reserve(static_cast<std::size_t>(m.frame_count) + 2 * s.frames.size());
  for (int f = 0; f < m.frame_count; ++f) {
    MocapFrame frame;
    frame.frame_number = f;
    frame.rate_hz = m.rate_hz;
    frame.device_t_ns = static_cast<std::int64_t>(std::llround(f / m.rate_hz * 1e9));
    frame.hardware_frame_number = f;
    frame.subject = "taiji";
    for (int j = 0; j < kJointCount; ++j) {
      frame.joint_in_world_m[static_cast<std::size_t>(j)] = m.pos(f, joint_at(j)).cast<float>();
      frame.occluded[static_cast<std::size_t>(j)] = !m.has(f, joint_at(j));
    }
    out.push_back(envelope(transport::kMocapTopic, to_ns(f / m.rate_hz), static_cast<std::uint64_t>(f), "sim-mocap", frame));
    if (sync) edges.push_back({to_ns(f / m.rate_hz), sync_edge(1, f + kBoxMocapCounterLead, f / m.rate_hz)});
  }
  std::size_t other = 0;
  SimLed led(s.options.seed ^ 0x1EDu);
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const DeliveredFrame& d = s.frames[i];
    const int row = static_cast<int>(i);
    // The exposure (simultaneous: the mocap moment the frame shows), once per frame: the box
    // counts exposures (a frame lost on the way was still exposed).
    const std::int64_t pulse = camera_pulse(d);
    if (sync && !d.duplicate) edges.push_back({to_ns(d.true_time_s), sync_edge(0, pulse, s.true_mocap_time_s[i])});
    KeypointFrame k;
    k.video_frame_index = d.index;
    k.capture_t_ns = d.stamp_ns;
    k.clock = ClockSource::kDevice;  // the camera's own clock (drifting), not the session's
    k.detector = "mvalign-sim";
    k.camera_id = "sim_cam";
    k.image_width = static_cast<std::uint32_t>(s.rig.nominal.intrinsics.width_px);
    k.image_height = static_cast<std::uint32_t>(s.rig.nominal.intrinsics.height_px);
    if (sync) k.led_level = led.level(pulse);
    k.persons.push_back({0, row_keypoints(s.seen.detected, row)});
    for (; other < s.seen.others.size() && s.seen.others[other].row <= row; ++other)
      if (s.seen.others[other].row == row) k.persons.push_back({1, s.seen.others[other].keypoints});
    out.push_back(envelope(transport::kKeypointsTopic, to_ns(d.true_time_s), static_cast<std::uint64_t>(i), "sim-detector", k));
    TruthFrame t;
    t.video_frame_index = d.index;
    t.video_time_s = d.true_time_s;
    t.mocap_time_s = s.true_mocap_time_s[i];
    t.camera = s.camera_per_frame[i];
    t.joints_px = row_keypoints(s.seen.truth, row);
    for (int j = 0; j < kJointCount; ++j) t.hidden[static_cast<std::size_t>(j)] = s.seen.hidden[i * kJointCount + static_cast<std::size_t>(j)] != 0;
    t.dropped_before = d.dropped_before;
    t.duplicate = d.duplicate;
    out.push_back(envelope(transport::kTruthTopic, to_ns(d.true_time_s), static_cast<std::uint64_t>(i), "sim-truth", t));
  }
  // The edges go through the box's protocol and back through the host's decoder, as a real box's would.
  std::stable_sort(edges.begin(), edges.end(), [](const PlannedEdge& a, const PlannedEdge& b) { return a.log_ns < b.log_ns; });
  const auto decoded = decode_sync_box_bytes(sync_box_bytes(edges), nullptr, host_of_box_ns);
  for (std::size_t e = 0; e < decoded.size(); ++e) out.push_back(envelope(transport::kSyncTopic, decoded[e].first, e, "sim-sync", decoded[e].second));
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.log_time_ns < b.log_time_ns; });
  return out;
}

Status render_session_video(const Session& s, const std::filesystem::path& path,
                            const std::function<Status(std::size_t, const std::vector<std::uint8_t>&)>& each_frame, int jpeg_quality) {
  const Intrinsics& in = s.rig.nominal.intrinsics;
  cv::VideoWriter writer;
  if (!path.empty() &&
      !writer.open(path.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), s.seen.detected.rate_hz, cv::Size(in.width_px, in.height_px)))
    return Status(ErrorCode::kIo, path.string() + ": cannot open a video writer (MJPG)");
  Renderer renderer(in.width_px, in.height_px);
  cv::Mat frame;
  std::vector<std::uint8_t> jpeg;
  SimLed led(0);
  const cv::Rect led_box = sim_led_region(in.width_px, in.height_px);
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    if (!s.frames[i].duplicate || frame.empty()) {
      std::array<Eigen::Vector3d, kJointCount> joints;
      joints_at(s.video.mocap, s.frames[i].true_time_s, &joints);
      renderer.render(joints, s.video_stature_m, s.camera_per_frame[i], &frame);
      // The sync box's LED in a corner of the picture, showing the frame code of its pulse.
      if (s.options.sync_box) frame(led_box).setTo(cv::Scalar::all(led.lit(camera_pulse(s.frames[i])) ? SimLed::kOn : SimLed::kOff));
    }
    if (writer.isOpened()) writer.write(frame);
    if (each_frame) {
      cv::imencode(".jpg", frame, jpeg, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality});
      MVALIGN_RETURN_IF_ERROR(each_frame(i, jpeg));
    }
  }
  return Status::ok();
}

Result<std::vector<std::filesystem::path>> write_session_files(const Session& s, const std::filesystem::path& dir,
                                                                const SessionFileOptions& o) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status(ErrorCode::kIo, dir.string() + ": cannot create: " + ec.message());
  const MarkerSequence markers = joints_as_markers(s.mocap.mocap);
  const std::vector<std::pair<std::filesystem::path, std::string>> files = {
      {dir / "mocap.c3d", write_c3d(markers)},
      {dir / "mocap.trc", write_trc(markers, "mocap.trc")},
      {dir / "keypoints.csv", write_keypoints_csv(s.seen.detected)},
      {dir / "camera.yml", write_opencv_calibration(s.rig.nominal)},
      {dir / "truth.csv", joint_table_csv(joint_table(s.seen.truth, s.true_mocap_time_s))},
      {dir / "truth_frames.csv", truth_frames_csv(s)},
      {dir / "phases.csv", phases_csv(s)},
  };
  std::filesystem::create_directories(dir / "oracle", ec);
  if (ec) return Status(ErrorCode::kIo, (dir / "oracle").string() + ": cannot create: " + ec.message());
  std::vector<std::filesystem::path> written;
  MVALIGN_RETURN_IF_ERROR(write_file_atomic(dir / "oracle" / "alignment.csv", joint_table_csv(oracle_table(s))));
  written.push_back(dir / "oracle" / "alignment.csv");
  for (const auto& [path, bytes] : files) {
    MVALIGN_RETURN_IF_ERROR(write_file_atomic(path, bytes));
    written.push_back(path);
  }
  if (o.openpose) {
    const std::filesystem::path folder = dir / "openpose";
    std::filesystem::create_directories(folder, ec);
    if (ec) return Status(ErrorCode::kIo, folder.string() + ": cannot create: " + ec.message());
    std::size_t other = 0;
    char name[64];
    for (std::size_t i = 0; i < s.frames.size(); ++i) {
      const int row = static_cast<int>(i);
      std::vector<std::array<Keypoint2, kJointCount>> people{row_keypoints(s.seen.detected, row)};
      for (; other < s.seen.others.size() && s.seen.others[other].row <= row; ++other)
        if (s.seen.others[other].row == row) people.push_back(s.seen.others[other].keypoints);
      std::snprintf(name, sizeof name, "video_%012lld_keypoints.json", static_cast<long long>(s.frames[i].index));
      MVALIGN_RETURN_IF_ERROR(write_file_atomic(folder / name, write_openpose_frame(people)));
    }
    written.push_back(folder);
  }
  if (o.recording) {
    const std::filesystem::path path = dir / "session.mcap";
    Result<recording::Recorder> rec = recording::Recorder::create(
        path, {{"pairing", std::string(pairing_name(s.options.pairing))}, {"seed", std::to_string(s.options.seed)}, {"tool", "mvalign-sim"}});
    if (!rec) return rec.status();
    // In log-time order, video frames among the rest, so that a replay sends each when it is due.
    const std::vector<recording::RecordedMessage> messages = session_messages(s);
    std::size_t next = 0;
    auto record_until = [&](std::uint64_t log_time_ns) -> Status {
      for (; next < messages.size() && messages[next].log_time_ns <= log_time_ns; ++next) {
        const recording::RecordedMessage& m = messages[next];
        MVALIGN_RETURN_IF_ERROR(rec->record(m.topic, m.log_time_ns, std::span<const std::uint8_t>(
                                                                     reinterpret_cast<const std::uint8_t*>(m.envelope.data()), m.envelope.size())));
      }
      return Status::ok();
    };
    if (o.video && o.video_in_recording) {
      MVALIGN_RETURN_IF_ERROR(render_session_video(s, dir / "video.avi", [&](std::size_t i, const std::vector<std::uint8_t>& jpeg) {
        if (Status st = record_until(static_cast<std::uint64_t>(to_ns(s.frames[i].true_time_s))); !st) return st;
        VideoFrame v;
        v.index = s.frames[i].index;
        v.exposure_start_t_ns = s.frames[i].stamp_ns;
        v.arrival_t_ns = s.frames[i].stamp_ns;
        v.clock = ClockSource::kDevice;  // the camera's own clock
        v.width = static_cast<std::uint32_t>(s.rig.nominal.intrinsics.width_px);
        v.height = static_cast<std::uint32_t>(s.rig.nominal.intrinsics.height_px);
        v.pixel_format = PixelFormat::kJpeg;
        v.camera_id = "sim_cam";
        v.data = jpeg;
        return rec->record(Message{{i, to_ns(s.frames[i].true_time_s), ClockSource::kSimulated, "sim-camera"}, std::move(v)},
                           static_cast<std::uint64_t>(to_ns(s.frames[i].true_time_s)));
      }, o.jpeg_quality));
      written.push_back(dir / "video.avi");
    }
    MVALIGN_RETURN_IF_ERROR(record_until(std::numeric_limits<std::uint64_t>::max()));
    MVALIGN_RETURN_IF_ERROR(rec->close());
    written.push_back(path);
  }
  if (o.video && !(o.recording && o.video_in_recording)) {
    MVALIGN_RETURN_IF_ERROR(render_session_video(s, dir / "video.avi", nullptr));
    written.push_back(dir / "video.avi");
  }
  if (o.video && s.options.sync_box) {  // where the LED is, as mvalign-client detect --led-region takes it
    const cv::Rect r = sim_led_region(s.rig.nominal.intrinsics.width_px, s.rig.nominal.intrinsics.height_px);
    MVALIGN_RETURN_IF_ERROR(write_file_atomic(dir / "led_region.txt", std::to_string(r.x) + "," + std::to_string(r.y) + "," +
                                                                          std::to_string(r.width) + "," + std::to_string(r.height) + "\n"));
    written.push_back(dir / "led_region.txt");
  }
  return written;
}

}  // namespace mvalign::sim
