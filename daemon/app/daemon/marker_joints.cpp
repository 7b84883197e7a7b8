#include "app/daemon/marker_joints.hpp"

#include <algorithm>

#include "formats/plugin_gait.hpp"

namespace mvalign {

std::optional<MocapFrame> MarkerJoints::joints_for(const MocapFrame& frame, const std::string& source) {
  if (frame.markers.empty()) return std::nullopt;
  const std::string key = source + "/" + frame.subject;
  if (streams_.size() >= kMaxStreams && !streams_.contains(key)) streams_.clear();  // input inventing subjects: bounded
  Stream& s = streams_[key];
  if (!frame.marker_names.empty() && frame.marker_names != s.markers.names) {
    s.markers.names = frame.marker_names;
    s.markers.source.path = source;
    s.markers.resize(1);
    s.plugin_gait = has_plugin_gait_markers(s.markers);
  }
  const bool has_joints = std::any_of(frame.occluded.begin(), frame.occluded.end(), [](bool o) { return !o; });
  if (has_joints || !s.plugin_gait || frame.markers.size() != s.markers.names.size()) return std::nullopt;
  for (std::size_t i = 0; i < frame.markers.size(); ++i) {
    const MarkerSample& m = frame.markers[i];
    s.markers.position_m[i] = m.position_m.cast<double>();
    s.markers.valid[i] = m.occluded ? 0 : 1;
    s.markers.residual_m[i] = m.residual_m;
  }
  Result<MocapSequence> joints = plugin_gait_joints(s.markers);
  if (!joints) return std::nullopt;  // the names were checked: only widths could fail, and they are the defaults
  ++filled_;
  MocapFrame out = frame;
  for (int k = 0; k < kJointCount; ++k) {
    const Joint j = joint_at(k);
    out.occluded[k] = !joints->has(0, j);
    out.joint_in_world_m[k] = out.occluded[k] ? Eigen::Vector3f::Zero() : Eigen::Vector3f(joints->pos(0, j).cast<float>());
  }
  return out;
}

}  // namespace mvalign
