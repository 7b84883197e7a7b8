#include "io/wire/envelope_codec.hpp"

#include <cmath>
#include <cstddef>
#include <cstring>
#include <vector>

#include "mvalign_generated.h"

namespace mvalign::wire {
namespace w = ::mvalign::proto;

namespace {

using flatbuffers::FlatBufferBuilder;
using flatbuffers::Offset;

template <class E, class F>
E cast_enum(F v) { return static_cast<E>(static_cast<std::uint8_t>(v)); }

// ---- encoding ---------------------------------------------------------------------------

std::vector<w::Keypoint2> encode_keypoints(const std::array<Keypoint2, kJointCount>& kps) {
  std::vector<w::Keypoint2> out;
  for (const Keypoint2& kp : kps) out.emplace_back(kp.x_px, kp.y_px, kp.confidence);
  return out;
}

Offset<w::Camera> encode_camera(FlatBufferBuilder& b, const CameraEstimate& c) {
  const Intrinsics& in = c.calibration.intrinsics;
  const w::Intrinsics intr(static_cast<std::uint32_t>(in.width_px), static_cast<std::uint32_t>(in.height_px),
                           in.fx_px, in.fy_px, in.cx_px, in.cy_px, in.distortion[0], in.distortion[1],
                           in.distortion[2], in.distortion[3], in.distortion[4]);
  const Eigen::Quaterniond& q = c.calibration.cam_from_world.rotation;
  const Eigen::Vector3d& t = c.calibration.cam_from_world.translation;
  const w::Pose3 pose(w::Quat(q.w(), q.x(), q.y(), q.z()), w::Vec3d(t.x(), t.y(), t.z()));
  return w::CreateCamera(b, &intr, &pose, c.rotation_sd_deg, c.position_sd_m, c.focal_estimated);
}

// The pixels come apart from the frame's fields so that a capture copies them once, into the buffer.
Offset<w::VideoFrame> encode_video_frame(FlatBufferBuilder& b, const VideoFrame& v, std::span<const std::uint8_t> pixels) {
  const auto camera_id = b.CreateString(v.camera_id);
  const auto data = pixels.empty() ? Offset<flatbuffers::Vector<std::uint8_t>>() : b.CreateVector(pixels.data(), pixels.size());
  return w::CreateVideoFrame(b, v.index, v.exposure_start_t_ns.value_or(0), v.exposure_start_t_ns.has_value(), v.arrival_t_ns,
                             cast_enum<w::ClockSource>(v.clock), v.width, v.height, cast_enum<w::PixelFormat>(v.pixel_format),
                             v.stride_bytes, camera_id, data, v.device_frame_id, v.dropped_before, v.source_dropped,
                             v.capture_dropped, cast_enum<w::ClockSource>(v.arrival_clock), v.full_width, v.full_height);
}

struct Encoder {
  FlatBufferBuilder& b;

  std::pair<w::Payload, Offset<void>> operator()(const MocapFrame& m) {
    std::vector<w::Joint3> joints;
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector3f& p = m.joint_in_world_m[static_cast<std::size_t>(j)];
      joints.emplace_back(w::Vec3(p.x(), p.y(), p.z()), m.occluded[static_cast<std::size_t>(j)]);
    }
    std::vector<w::Marker3> markers;
    for (const MarkerSample& s : m.markers)
      markers.emplace_back(w::Vec3(s.position_m.x(), s.position_m.y(), s.position_m.z()), s.residual_m, s.occluded);
    const Timecode& t = m.timecode;
    const w::Timecode tc(t.hours, t.minutes, t.seconds, t.frames, t.sub_frame, t.field_flag, t.standard, t.sub_frames_per_frame);
    auto subject = b.CreateString(m.subject);
    auto jv = b.CreateVectorOfStructs(joints);
    Offset<flatbuffers::Vector<const w::Marker3*>> mv;
    if (!markers.empty()) mv = b.CreateVectorOfStructs(markers);
    Offset<flatbuffers::Vector<Offset<flatbuffers::String>>> names;
    if (!m.marker_names.empty()) names = b.CreateVectorOfStrings(m.marker_names);
    auto off = w::CreateMocapFrame(b, m.frame_number, m.rate_hz, &tc, m.device_t_ns, m.latency_s,
                                   m.hardware_frame_number, subject, jv, mv, names);
    return {w::Payload::MocapFrame, off.Union()};
  }

  std::pair<w::Payload, Offset<void>> operator()(const KeypointFrame& k) {
    std::vector<Offset<w::Person>> persons;
    for (const DetectedPerson& p : k.persons) {
      const std::vector<w::Keypoint2> kps = encode_keypoints(p.keypoints);
      persons.push_back(w::CreatePersonDirect(b, p.person_id, &kps));
    }
    auto off = w::CreateKeypointFrameDirect(b, k.video_frame_index, k.capture_t_ns, cast_enum<w::ClockSource>(k.clock),
                                            k.detector.c_str(), k.camera_id.c_str(), &persons, k.image_width, k.image_height, k.led_level);
    return {w::Payload::KeypointFrame, off.Union()};
  }

  std::pair<w::Payload, Offset<void>> operator()(const VideoFrame& v) {
    return {w::Payload::VideoFrame, encode_video_frame(b, v, v.data).Union()};
  }

  std::pair<w::Payload, Offset<void>> operator()(const SyncEvent& s) {
    auto off = w::CreateSyncEvent(b, s.channel, s.rising ? w::SyncEdge::Rising : w::SyncEdge::Falling, s.counter, s.t_ns,
                                  s.host_t_ns, s.host_uncertainty_ns, cast_enum<w::ClockSource>(s.host_clock), s.box_id);
    return {w::Payload::SyncEvent, off.Union()};
  }

  std::pair<w::Payload, Offset<void>> operator()(const AlignmentResult& r) {
    auto cam = encode_camera(b, r.camera);
    std::vector<w::JointResult> joints;
    for (const JointAlignment& j : r.joints)
      joints.emplace_back(w::Vec2(j.projected_px.x(), j.projected_px.y()), w::Vec2(j.detected_px.x(), j.detected_px.y()),
                          j.residual_px, j.confidence, static_cast<w::JointFlag>(j.flags));
    const w::Vec2 offset(r.offset_px.x(), r.offset_px.y());
    const StageTimes& s = r.stage_times;
    const w::StageTimes st(s.received_t_ns, s.cleaned_t_ns, s.aligned_t_ns, s.published_t_ns);
    auto off = w::CreateAlignmentResultDirect(b, r.video_frame_index, r.mocap_time_s, cast_enum<w::ResultState>(r.state),
                                              cam, &offset, &joints, r.temporal_confidence, r.spatial_confidence,
                                              r.mean_residual_px, &st);
    return {w::Payload::AlignmentResult, off.Union()};
  }

  std::pair<w::Payload, Offset<void>> operator()(const DaemonStatus& s) {
    std::vector<Offset<w::StreamStats>> streams;
    for (const StreamStats& x : s.streams)
      streams.push_back(w::CreateStreamStatsDirect(b, x.name.c_str(), x.rate_hz, x.received, x.dropped, x.reordered,
                                                   x.duplicated, x.rejected, x.last_t_ns, x.stalled));
    std::vector<Offset<w::StageLatency>> lat;
    for (const StageLatency& x : s.latencies) lat.push_back(w::CreateStageLatencyDirect(b, x.name.c_str(), x.p50_ms, x.p99_ms));
    auto off = w::CreateStatusDirect(b, cast_enum<w::DaemonState>(s.state), s.uptime_s, &streams, &lat, s.sync_confidence,
                                     s.camera_rotation_sd_deg, s.camera_position_sd_m, s.lag_frames, s.recording,
                                     s.recording_path.c_str(), s.message.c_str());
    return {w::Payload::Status, off.Union()};
  }

  std::pair<w::Payload, Offset<void>> operator()(const ControlRequest& r) {
    auto off = w::CreateControlRequestDirect(b, r.request_id, cast_enum<w::ControlCommand>(r.command), r.argument.c_str());
    return {w::Payload::ControlRequest, off.Union()};
  }

  std::pair<w::Payload, Offset<void>> operator()(const ControlReply& r) {
    auto off = w::CreateControlReplyDirect(b, r.request_id, r.ok, r.message.c_str(), cast_enum<w::DaemonState>(r.state));
    return {w::Payload::ControlReply, off.Union()};
  }

  std::pair<w::Payload, Offset<void>> operator()(const Heartbeat& h) {
    return {w::Payload::Heartbeat, w::CreateHeartbeat(b, h.period_ms).Union()};
  }

  std::pair<w::Payload, Offset<void>> operator()(const TruthFrame& t) {
    auto camera = encode_camera(b, CameraEstimate{t.camera, -1, -1, false});
    auto joints = b.CreateVectorOfStructs(encode_keypoints(t.joints_px));
    std::vector<std::uint8_t> hidden(t.hidden.begin(), t.hidden.end());
    auto hidden_v = b.CreateVector(hidden);
    return {w::Payload::TruthFrame, w::CreateTruthFrame(b, t.video_frame_index, t.video_time_s, t.mocap_time_s, camera, joints,
                                                        hidden_v, t.dropped_before, t.duplicate).Union()};
  }
};

// ---- decoding ---------------------------------------------------------------------------

std::string str(const flatbuffers::String* s) { return s ? s->str() : std::string(); }

template <class V>
Status check_joint_count(const V* v, const char* field) {
  const std::size_t n = v ? v->size() : 0;
  if (n != static_cast<std::size_t>(kJointCount))
    return parse_error(std::string(field) + " has " + std::to_string(n) + " joints, expected " +
                       std::to_string(kJointCount));
  return Status::ok();
}

void decode_keypoints_into(const flatbuffers::Vector<const w::Keypoint2*>& v, std::array<Keypoint2, kJointCount>* out) {
  for (int j = 0; j < kJointCount; ++j) {
    const w::Keypoint2* kp = v.Get(static_cast<flatbuffers::uoffset_t>(j));
    Keypoint2& k = (*out)[static_cast<std::size_t>(j)];
    k = {kp->x_px(), kp->y_px(), kp->confidence()};
    if (!std::isfinite(k.x_px) || !std::isfinite(k.y_px) || !std::isfinite(k.confidence)) k = {};
  }
}

Result<Payload> decode_mocap(const w::MocapFrame& f) {
  MVALIGN_RETURN_IF_ERROR(check_joint_count(f.joints(), "MocapFrame.joints"));
  MocapFrame m;
  m.frame_number = f.frame_number();
  m.rate_hz = f.rate_hz();
  if (const w::Timecode* t = f.timecode())
    m.timecode = {t->hours(), t->minutes(), t->seconds(), t->frames(), t->sub_frame(), t->field_flag(), t->standard(), t->sub_frames_per_frame()};
  m.device_t_ns = f.device_t_ns();
  m.latency_s = f.latency_s();
  m.hardware_frame_number = f.hardware_frame_number();
  m.subject = str(f.subject());
  for (int j = 0; j < kJointCount; ++j) {
    const w::Joint3* p = f.joints()->Get(static_cast<flatbuffers::uoffset_t>(j));
    const w::Vec3& v = p->position_m();
    m.joint_in_world_m[static_cast<std::size_t>(j)] = {v.x(), v.y(), v.z()};
    m.occluded[static_cast<std::size_t>(j)] = p->occluded() || !std::isfinite(v.x()) || !std::isfinite(v.y()) || !std::isfinite(v.z());
  }
  if (f.markers())
    for (const w::Marker3* s : *f.markers())
      m.markers.push_back({{s->position_m().x(), s->position_m().y(), s->position_m().z()}, s->residual_m(), s->occluded()});
  if (f.marker_names()) {
    for (const flatbuffers::String* s : *f.marker_names()) m.marker_names.push_back(str(s));
    if (!m.markers.empty() && m.marker_names.size() != m.markers.size())
      return parse_error("MocapFrame.marker_names has " + std::to_string(m.marker_names.size()) + " names for " +
                         std::to_string(m.markers.size()) + " markers");
  }
  return Payload(std::move(m));
}

Result<Payload> decode_keypoints(const w::KeypointFrame& f) {
  KeypointFrame k;
  k.video_frame_index = f.video_frame_index();
  k.capture_t_ns = f.capture_t_ns();
  k.clock = cast_enum<ClockSource>(f.clock());
  k.detector = str(f.detector());
  k.camera_id = str(f.camera_id());
  k.image_width = f.image_width();
  k.image_height = f.image_height();
  k.led_level = f.led_level();
  if (f.persons()) {
    for (const w::Person* p : *f.persons()) {
      MVALIGN_RETURN_IF_ERROR(check_joint_count(p->keypoints(), "KeypointFrame.persons[].keypoints"));
      DetectedPerson d;
      d.person_id = p->person_id();
      decode_keypoints_into(*p->keypoints(), &d.keypoints);
      k.persons.push_back(d);
    }
  }
  return Payload(std::move(k));
}

Result<Payload> decode_video(const w::VideoFrame& f) {
  VideoFrame v;
  v.index = f.index();
  if (f.exposure_start_known()) v.exposure_start_t_ns = f.exposure_start_t_ns();
  v.arrival_t_ns = f.arrival_t_ns();
  v.clock = cast_enum<ClockSource>(f.clock());
  v.width = f.width();
  v.height = f.height();
  v.pixel_format = cast_enum<PixelFormat>(f.pixel_format());
  v.stride_bytes = f.stride_bytes();
  v.camera_id = str(f.camera_id());
  if (f.data()) v.data.assign(f.data()->begin(), f.data()->end());
  v.device_frame_id = f.device_frame_id();
  v.dropped_before = f.dropped_before();
  v.source_dropped = f.source_dropped();
  v.capture_dropped = f.capture_dropped();
  v.arrival_clock = cast_enum<ClockSource>(f.arrival_clock());
  v.full_width = f.full_width();
  v.full_height = f.full_height();
  return Payload(std::move(v));
}

CameraEstimate decode_camera(const w::Camera* c) {
  CameraEstimate e;
  if (!c) return e;
  if (const w::Intrinsics* i = c->intrinsics()) {
    Intrinsics& in = e.calibration.intrinsics;
    in.width_px = static_cast<int>(i->width_px());
    in.height_px = static_cast<int>(i->height_px());
    in.fx_px = i->fx_px(); in.fy_px = i->fy_px(); in.cx_px = i->cx_px(); in.cy_px = i->cy_px();
    in.distortion = {i->k1(), i->k2(), i->p1(), i->p2(), i->k3()};
  }
  if (const w::Pose3* p = c->cam_from_world()) {
    Eigen::Quaterniond q(p->rotation().w(), p->rotation().x(), p->rotation().y(), p->rotation().z());
    if (q.norm() > 0) q.normalize(); else q.setIdentity();
    e.calibration.cam_from_world.rotation = q;
    e.calibration.cam_from_world.translation = {p->translation_m().x(), p->translation_m().y(), p->translation_m().z()};
    e.calibration.has_pose = true;
  }
  e.rotation_sd_deg = c->rotation_sd_deg();
  e.position_sd_m = c->position_sd_m();
  e.focal_estimated = c->focal_estimated();
  return e;
}

Result<Payload> decode_truth(const w::TruthFrame& f) {
  MVALIGN_RETURN_IF_ERROR(check_joint_count(f.joints_px(), "TruthFrame.joints_px"));
  MVALIGN_RETURN_IF_ERROR(check_joint_count(f.hidden(), "TruthFrame.hidden"));
  TruthFrame t;
  t.video_frame_index = f.video_frame_index();
  t.video_time_s = f.video_time_s();
  t.mocap_time_s = f.mocap_time_s();
  t.camera = decode_camera(f.camera()).calibration;
  decode_keypoints_into(*f.joints_px(), &t.joints_px);
  for (int j = 0; j < kJointCount; ++j) t.hidden[static_cast<std::size_t>(j)] = f.hidden()->Get(static_cast<flatbuffers::uoffset_t>(j));
  t.dropped_before = f.dropped_before();
  t.duplicate = f.duplicate();
  return Payload(std::move(t));
}

Result<Payload> decode_result(const w::AlignmentResult& f) {
  MVALIGN_RETURN_IF_ERROR(check_joint_count(f.joints(), "AlignmentResult.joints"));
  AlignmentResult r;
  r.video_frame_index = f.video_frame_index();
  r.mocap_time_s = f.mocap_time_s();
  r.state = cast_enum<ResultState>(f.state());
  r.camera = decode_camera(f.camera());
  if (f.offset_px()) r.offset_px = {f.offset_px()->x(), f.offset_px()->y()};
  for (int j = 0; j < kJointCount; ++j) {
    const w::JointResult* x = f.joints()->Get(static_cast<flatbuffers::uoffset_t>(j));
    JointAlignment& out = r.joints[static_cast<std::size_t>(j)];
    out.projected_px = {x->projected_px().x(), x->projected_px().y()};
    out.detected_px = {x->detected_px().x(), x->detected_px().y()};
    out.residual_px = x->residual_px();
    out.confidence = x->confidence();
    out.flags = static_cast<std::uint8_t>(x->flags());
  }
  r.temporal_confidence = f.temporal_confidence();
  r.spatial_confidence = f.spatial_confidence();
  r.mean_residual_px = f.mean_residual_px();
  if (const w::StageTimes* s = f.stage_times())
    r.stage_times = {s->received_t_ns(), s->cleaned_t_ns(), s->aligned_t_ns(), s->published_t_ns()};
  return Payload(std::move(r));
}

Result<Payload> decode_status(const w::Status& f) {
  DaemonStatus s;
  s.state = cast_enum<DaemonState>(f.state());
  s.uptime_s = f.uptime_s();
  if (f.streams())
    for (const w::StreamStats* x : *f.streams())
      s.streams.push_back({str(x->name()), x->rate_hz(), x->received(), x->dropped(), x->reordered(), x->duplicated(),
                           x->rejected(), x->last_t_ns(), x->stalled()});
  if (f.latencies())
    for (const w::StageLatency* x : *f.latencies()) s.latencies.push_back({str(x->name()), x->p50_ms(), x->p99_ms()});
  s.sync_confidence = f.sync_confidence();
  s.camera_rotation_sd_deg = f.camera_rotation_sd_deg();
  s.camera_position_sd_m = f.camera_position_sd_m();
  s.lag_frames = f.lag_frames();
  s.recording = f.recording();
  s.recording_path = str(f.recording_path());
  s.message = str(f.message());
  return Payload(std::move(s));
}

std::string finish_envelope(FlatBufferBuilder& b, const EnvelopeHeader& h, w::Payload type, Offset<void> payload) {
  auto source = b.CreateString(h.source);
  auto env = w::CreateEnvelope(b, h.seq, h.t_ns, cast_enum<w::ClockSource>(h.clock), source, type, payload);
  b.Finish(env, kFileIdentifier);
  return std::string(reinterpret_cast<const char*>(b.GetBufferPointer()), b.GetSize());
}

}  // namespace

std::string encode(const Message& message) {
  FlatBufferBuilder b(1024);
  const auto [type, payload] = std::visit(Encoder{b}, message.payload);
  return finish_envelope(b, message.header, type, payload);
}

std::string encode_video(const EnvelopeHeader& header, const VideoFrame& frame, std::span<const std::uint8_t> pixels) {
  FlatBufferBuilder b(pixels.size() + 512);
  return finish_envelope(b, header, w::Payload::VideoFrame, encode_video_frame(b, frame, pixels).Union());
}

namespace {
Result<Message> decode_aligned(std::span<const std::uint8_t> bytes);
}  // namespace

// FlatBuffers reads its scalars in place, aligned to their size; a ZeroMQ message's bytes may sit
// at any address (small messages live inside the message object, batched ones at any offset of
// the receive buffer), so a misaligned one is decoded from an aligned copy (every field is copied
// out of the buffer anyway).
Result<Message> decode(std::span<const std::uint8_t> bytes) {
  if (reinterpret_cast<std::uintptr_t>(bytes.data()) % alignof(std::uint64_t) == 0) return decode_aligned(bytes);  // the widest scalar
  thread_local std::vector<std::uint64_t> scratch;
  scratch.resize(bytes.size() / sizeof(std::uint64_t) + 1);
  std::memcpy(scratch.data(), bytes.data(), bytes.size());
  return decode_aligned({reinterpret_cast<const std::uint8_t*>(scratch.data()), bytes.size()});
}

namespace {
Result<Message> decode_aligned(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 8) return parse_error("message of " + std::to_string(bytes.size()) + " bytes is too short for an Envelope");
  if (bytes.size() > kMaxMessageBytes)
    return parse_error("message of " + std::to_string(bytes.size()) + " bytes exceeds the limit of " + std::to_string(kMaxMessageBytes));
  if (!flatbuffers::BufferHasIdentifier(bytes.data(), kFileIdentifier))
    return parse_error("message does not carry the Envelope identifier \"MVA1\"");
  flatbuffers::Verifier verifier(bytes.data(), bytes.size(), /*max_depth=*/64, /*max_tables=*/1000000);
  if (!w::VerifyEnvelopeBuffer(verifier)) return parse_error("Envelope failed FlatBuffers verification");
  const w::Envelope* env = w::GetEnvelope(bytes.data());
  Message m;
  m.header = {env->seq(), env->t_ns(), cast_enum<ClockSource>(env->clock()), str(env->source())};
  if (env->payload_type() == w::Payload::NONE || !env->payload())
    return parse_error("Envelope has no payload");
  Result<Payload> payload = parse_error("Envelope has no payload");
  switch (env->payload_type()) {
    case w::Payload::MocapFrame: payload = decode_mocap(*env->payload_as_MocapFrame()); break;
    case w::Payload::KeypointFrame: payload = decode_keypoints(*env->payload_as_KeypointFrame()); break;
    case w::Payload::VideoFrame: payload = decode_video(*env->payload_as_VideoFrame()); break;
    case w::Payload::SyncEvent: {
      const w::SyncEvent* s = env->payload_as_SyncEvent();
      payload = Payload(SyncEvent{s->channel(), s->edge() == w::SyncEdge::Rising, s->counter(), s->t_ns(), s->host_t_ns(),
                                  s->host_uncertainty_ns(), cast_enum<ClockSource>(s->host_clock()), s->box_id()});
      break;
    }
    case w::Payload::AlignmentResult: payload = decode_result(*env->payload_as_AlignmentResult()); break;
    case w::Payload::Status: payload = decode_status(*env->payload_as_Status()); break;
    case w::Payload::ControlRequest: {
      const w::ControlRequest* r = env->payload_as_ControlRequest();
      payload = Payload(ControlRequest{r->request_id(), cast_enum<ControlCommand>(r->command()), str(r->argument())});
      break;
    }
    case w::Payload::ControlReply: {
      const w::ControlReply* r = env->payload_as_ControlReply();
      payload = Payload(ControlReply{r->request_id(), r->ok(), str(r->message()), cast_enum<DaemonState>(r->state())});
      break;
    }
    case w::Payload::Heartbeat: payload = Payload(Heartbeat{env->payload_as_Heartbeat()->period_ms()}); break;
    case w::Payload::TruthFrame: payload = decode_truth(*env->payload_as_TruthFrame()); break;
    default:
      return parse_error("Envelope payload type " + std::to_string(static_cast<int>(env->payload_type())) +
                         " is unknown to this build (newer sender?)");
  }
  if (!payload) return payload.status();
  m.payload = std::move(*payload);
  return m;
}
}  // namespace

const char* payload_name(const Payload& payload) {
  static constexpr const char* kNames[] = {"MocapFrame",      "KeypointFrame", "VideoFrame",
                                           "SyncEvent",       "AlignmentResult", "Status",
                                           "ControlRequest",  "ControlReply",  "Heartbeat",
                                           "TruthFrame"};
  return kNames[payload.index()];
}

}  // namespace mvalign::wire
