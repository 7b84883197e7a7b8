#include "align/online/mocap_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mvalign {
namespace {

template <class V>
void erase_front(V& v, std::size_t n) {
  v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(std::min(n, v.size())));
}

}  // namespace

void MocapBuffer::set_reference(MocapSequence reference) {
  mocap_ = std::move(reference);
  fixed_ = true;
}

void MocapBuffer::clear() {
  if (!fixed_) mocap_ = MocapSequence{};
}

std::int64_t MocapBuffer::end_number() const {
  return fixed_ ? std::numeric_limits<std::int64_t>::max() : first_number_ + mocap_.frame_count;
}

int MocapBuffer::frames_before(std::int64_t end) const {
  return static_cast<int>(std::clamp<std::int64_t>(end - first_number_, 0, mocap_.frame_count));
}

void MocapBuffer::restart(const MocapFrame& frame) {
  first_number_ = frame.frame_number;
  mocap_.start_time_s = frame.frame_number / frame.rate_hz;
}

// Fill a short gap behind (dropped frames) so that interpolation works across it.
void MocapBuffer::fill_gap_behind(int at, Joint joint) {
  int last = at - 1;
  while (last >= 0 && at - last <= 10 && !mocap_.has(last, joint)) --last;
  if (last < 0 || at - last <= 1 || at - last > 10 || !mocap_.has(last, joint)) return;
  for (int k = last + 1; k < at; ++k) {
    const double a = static_cast<double>(k - last) / (at - last);
    mocap_.joint_in_world_m[MocapSequence::at(k, joint)] = (1 - a) * mocap_.pos(last, joint) + a * mocap_.pos(at, joint);
    mocap_.valid[MocapSequence::at(k, joint)] = 1;
  }
}

void MocapBuffer::feed(const MocapFrame& frame) {
  if (fixed_ || !(frame.rate_hz > 0)) return;
  if (mocap_.frame_count == 0 || std::abs(frame.rate_hz - mocap_.rate_hz) > 1e-6) {
    mocap_ = MocapSequence{};
    mocap_.rate_hz = frame.rate_hz;
    mocap_.source.format = "stream";
    restart(frame);
  }
  std::int64_t f = frame.frame_number - first_number_;
  if (f < 0) return;  // older than what we keep
  if (f - mocap_.frame_count > static_cast<std::int64_t>(10 * mocap_.rate_hz)) {  // a long silence: start again
    restart(frame);
    mocap_.resize(0);
    f = 0;
  }
  if (f >= mocap_.frame_count) {  // grow, keeping what is there (MocapSequence::resize clears)
    mocap_.frame_count = static_cast<int>(f) + 1;
    mocap_.joint_in_world_m.resize(static_cast<std::size_t>(mocap_.frame_count) * kJointCount, Eigen::Vector3d::Zero());
    mocap_.valid.resize(static_cast<std::size_t>(mocap_.frame_count) * kJointCount, 0);
  }
  const int at = static_cast<int>(f);
  for (int j = 0; j < kJointCount; ++j) {
    const Joint joint = joint_at(j);
    if (frame.occluded[static_cast<std::size_t>(j)]) continue;
    mocap_.joint_in_world_m[MocapSequence::at(at, joint)] = frame.joint_in_world_m[static_cast<std::size_t>(j)].cast<double>();
    mocap_.valid[MocapSequence::at(at, joint)] = 1;
    fill_gap_behind(at, joint);
  }
  // Bounded memory: drop the oldest 10 s once we hold more than keep_s + 10 s.
  const int keep = static_cast<int>(keep_s_ * mocap_.rate_hz), chunk = static_cast<int>(10 * mocap_.rate_hz);
  if (mocap_.frame_count > keep + chunk) {
    erase_front(mocap_.joint_in_world_m, static_cast<std::size_t>(chunk) * kJointCount);
    erase_front(mocap_.valid, static_cast<std::size_t>(chunk) * kJointCount);
    mocap_.frame_count -= chunk;
    first_number_ += chunk;
    mocap_.start_time_s += chunk / mocap_.rate_hz;
  }
}

}  // namespace mvalign
