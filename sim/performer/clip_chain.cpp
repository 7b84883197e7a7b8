#include "sim/performer/clip_chain.hpp"

#include <algorithm>
#include <cmath>

namespace mvalign::sim {
namespace {

Eigen::Vector3d pelvis(const MocapSequence& m, int f) { return 0.5 * (m.pos(f, Joint::kLHip) + m.pos(f, Joint::kRHip)); }

// The sequence resampled at `rate_hz` (linear), so that clips of other rates join.
MocapSequence resampled(const MocapSequence& in, double rate_hz) {
  if (std::abs(in.rate_hz - rate_hz) < 1e-9) return in;
  MocapSequence out;
  out.source = in.source;
  out.rate_hz = rate_hz;
  out.resize(std::max(1, static_cast<int>(std::floor(in.duration_s() * rate_hz))));
  for (int f = 0; f < out.frame_count; ++f) {
    const double x = std::min(f * in.rate_hz / rate_hz, in.frame_count - 1.0);
    const int a = static_cast<int>(x), b = std::min(a + 1, in.frame_count - 1);
    const double u = x - a;
    for (int j = 0; j < kJointCount; ++j) {
      const Joint joint = joint_at(j);
      if (!in.has(a, joint) || !in.has(b, joint)) continue;
      out.joint_in_world_m[MocapSequence::at(f, joint)] = (1 - u) * in.pos(a, joint) + u * in.pos(b, joint);
      out.valid[MocapSequence::at(f, joint)] = 1;
    }
  }
  return out;
}

}  // namespace

Result<Performance> chain_clips(const std::vector<MocapSequence>& clips, double blend_s) {
  if (clips.empty()) return invalid_argument("no clips to chain");
  const double rate = clips.front().rate_hz;
  if (!(rate > 0)) return invalid_argument("the first clip has no frame rate");
  Performance p;
  MocapSequence& m = p.mocap;
  m.rate_hz = rate;
  m.source.format = "chained";
  m.source.units = "m";
  m.source.up_axis = "Z";
  std::vector<Eigen::Vector3d> positions;
  std::vector<std::uint8_t> valid;
  int frames = 0;
  for (std::size_t c = 0; c < clips.size(); ++c) {
    const MocapSequence clip = resampled(clips[c], rate);
    if (clip.frame_count < 2) return invalid_argument("clip " + std::to_string(c + 1) + " (" + clip.source.path + ") is too short");
    if (!clip.has(0, Joint::kLHip) || !clip.has(0, Joint::kRHip))
      return invalid_argument("clip " + std::to_string(c + 1) + " (" + clip.source.path + ") has no hips in its first frame");
    Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    if (frames > 0) {
      shift = pelvis(m, frames - 1) - pelvis(clip, 0);
      shift.z() = 0;
    }
    m.source.path += (c ? "+" : "") + clip.source.path;
    Phase phase;
    phase.form = static_cast<int>(c) + 1;
    phase.key = static_cast<int>(c);
    phase.seconds = clip.duration_s();
    p.score.push_back(phase);
    p.phase_start_s.push_back(frames / rate);
    // Cross-fade: the first `blend` frames of the clip move from the last pose towards their own.
    const int blend = std::min(static_cast<int>(blend_s * rate), clip.frame_count - 1);
    const int base = frames;
    frames += clip.frame_count;
    positions.resize(static_cast<std::size_t>(frames) * kJointCount, Eigen::Vector3d::Zero());
    valid.resize(static_cast<std::size_t>(frames) * kJointCount, 0);
    for (int f = 0; f < clip.frame_count; ++f)
      for (int j = 0; j < kJointCount; ++j) {
        const Joint joint = joint_at(j);
        const std::size_t at = MocapSequence::at(base + f, joint);
        if (!clip.has(f, joint)) continue;
        Eigen::Vector3d x = clip.pos(f, joint) + shift;
        if (base > 0 && f < blend && valid[MocapSequence::at(base - 1, joint)]) {
          const double u = 0.5 - 0.5 * std::cos(M_PI * (f + 1) / (blend + 1));  // 0 -> 1, smooth
          const Eigen::Vector3d start_gap = positions[MocapSequence::at(base - 1, joint)] - (clip.pos(0, joint) + shift);
          x += (1 - u) * start_gap;
        }
        positions[at] = x;
        valid[at] = 1;
      }
    m.frame_count = frames;
    m.joint_in_world_m = positions;
    m.valid = valid;
  }
  p.phase_start_s.push_back(frames / rate);
  return p;
}

}  // namespace mvalign::sim
