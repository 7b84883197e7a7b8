#include "io/transport/input_gate.hpp"

#include <cmath>
#include <cstdio>

namespace mvalign::transport {
namespace {

std::size_t index_of(InputStream s) { return static_cast<std::size_t>(s); }
bool follows_one_source(InputStream s) { return s == InputStream::kMocap || s == InputStream::kKeypoints; }

std::string format(const char* fmt, double a, double b = 0) {
  char text[160];
  std::snprintf(text, sizeof text, fmt, a, b);
  return text;
}

std::optional<std::string> implausible_mocap(const MocapFrame& f, const InputLimits& l) {
  if (f.frame_number < 0) return "mocap frame number " + std::to_string(f.frame_number) + " is negative";
  if (!(f.rate_hz > 0 && f.rate_hz <= l.max_mocap_rate_hz)) return format("mocap rate %g Hz is outside (0, %g]", f.rate_hz, l.max_mocap_rate_hz);
  if (f.markers.size() > l.max_markers) return std::to_string(f.markers.size()) + " markers in one mocap frame (at most " + std::to_string(l.max_markers) + ")";
  for (int j = 0; j < kJointCount; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (f.occluded[k]) continue;
    const double d = f.joint_in_world_m[k].cast<double>().norm();
    if (d > l.max_joint_distance_m)
      return "mocap joint " + std::string(joint_name(joint_at(j))) + format(" is %.1f m from the origin (at most %g m): not metres?", d, l.max_joint_distance_m);
  }
  return std::nullopt;
}

std::optional<std::string> implausible_keypoints(const KeypointFrame& f, const InputLimits& l) {
  if (f.video_frame_index < 0) return "video frame index " + std::to_string(f.video_frame_index) + " is negative";
  if (f.persons.size() > l.max_persons) return std::to_string(f.persons.size()) + " persons in one keypoint frame (at most " + std::to_string(l.max_persons) + ")";
  for (const DetectedPerson& p : f.persons)
    for (const Keypoint2& k : p.keypoints)
      if (std::abs(k.x_px) > l.max_keypoint_px || std::abs(k.y_px) > l.max_keypoint_px)
        return format("a keypoint at (%g, %g) px, beyond any image", k.x_px, k.y_px);
  return std::nullopt;
}

}  // namespace

InputGate::InputGate(InputLimits limits) : limits_(std::move(limits)) {
  for (auto [stream, source] : {std::pair{InputStream::kMocap, &limits_.mocap_source}, {InputStream::kKeypoints, &limits_.keypoints_source}})
    if (!source->empty()) followed_[index_of(stream)] = *source, pinned_[index_of(stream)] = true;
}

std::optional<std::string> InputGate::refuse_source(InputStream stream, const std::string& source, std::int64_t now_ns) {
  const std::size_t k = index_of(stream);
  if (!follows_one_source(stream)) {
    if (!numbering_[k].count(source) && numbering_[k].size() >= limits_.max_sources)
      return "'" + source + "': more than " + std::to_string(limits_.max_sources) + " sources of " + stream_name(stream);
    return std::nullopt;
  }
  const bool free = followed_[k].empty() || now_ns - followed_last_ns_[k] > static_cast<std::int64_t>(limits_.follow_stall_s * 1e9);
  if (pinned_[k] && source != followed_[k])
    return "'" + source + "' is not the " + stream_name(stream) + " source configured ('" + followed_[k] + "')";
  if (source != followed_[k] && !free) return "'" + source + "' is a second " + stream_name(stream) + " source: following '" + followed_[k] + "'";
  return std::nullopt;
}

std::optional<std::string> InputGate::refuse_jump(Numbering* n, std::int64_t number, double rate_hz, std::int64_t now_ns) {
  if (n->last == kNone) {
    n->last = number, n->last_ns = now_ns;
    return std::nullopt;
  }
  const double elapsed_s = (now_ns - n->last_ns) * 1e-9;
  const double step = static_cast<double>(number) - static_cast<double>(n->last);
  if (std::abs(step) <= rate_hz * (elapsed_s + limits_.max_jump_s)) {
    if (number > n->last) n->last = number, n->last_ns = now_ns;
    n->candidate = kNone, n->agreeing = 0;
    return std::nullopt;
  }
  // A jump: the numbering it starts becomes the stream's once enough frames follow it in step.
  const double from_candidate = static_cast<double>(number) - static_cast<double>(n->candidate);
  n->agreeing = n->candidate != kNone && from_candidate > 0 && from_candidate <= rate_hz * 10 ? n->agreeing + 1 : 1;
  n->candidate = number;
  if (n->agreeing >= limits_.rejump_frames) {
    n->last = number, n->last_ns = now_ns, n->candidate = kNone, n->agreeing = 0;
    return std::nullopt;
  }
  return format("frame number jumps by %+.0f after %.3f s", step, elapsed_s) + " (refused until " + std::to_string(limits_.rejump_frames) + " frames follow it in step)";
}

void InputGate::restart(InputStream stream, const std::string& source) { numbering_[index_of(stream)].erase(source); }

std::optional<std::string> InputGate::refuse_content(InputStream stream, const Message& m, std::int64_t now_ns) {
  const std::size_t k = index_of(stream);
  if (follows_one_source(stream) && followed_[k] != m.header.source) numbering_[k].clear();  // a new source: numbered afresh
  std::optional<std::string> why = implausible(stream, m, now_ns);
  if (!why && follows_one_source(stream)) followed_[k] = m.header.source, followed_last_ns_[k] = now_ns;
  return why;
}

std::optional<std::string> InputGate::implausible(InputStream stream, const Message& m, std::int64_t now_ns) {
  Numbering& n = numbering_[index_of(stream)][m.header.source];
  if (const auto* f = std::get_if<MocapFrame>(&m.payload)) {
    if (auto why = implausible_mocap(*f, limits_)) return why;
    return refuse_jump(&n, f->frame_number, f->rate_hz, now_ns);
  }
  if (const auto* f = std::get_if<KeypointFrame>(&m.payload)) {
    if (auto why = implausible_keypoints(*f, limits_)) return why;
    return refuse_jump(&n, f->video_frame_index, limits_.max_video_rate_hz, now_ns);
  }
  if (const auto* f = std::get_if<VideoFrame>(&m.payload)) {
    if (f->index < 0) return "video frame index " + std::to_string(f->index) + " is negative";
    if (f->width > 32768 || f->height > 32768) return "video frame of " + std::to_string(f->width) + " x " + std::to_string(f->height) + " pixels";
  }
  return std::nullopt;
}

}  // namespace mvalign::transport
