#include "core/sequence.hpp"

#include <algorithm>
#include <cctype>

namespace mvalign {

int MarkerSequence::find(std::string_view name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  auto iequal = [](std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
             return std::tolower(static_cast<unsigned char>(x)) ==
                    std::tolower(static_cast<unsigned char>(y));
           });
  };
  for (std::size_t i = 0; i < names.size(); ++i)
    if (iequal(names[i], name)) return static_cast<int>(i);
  return -1;
}

void MarkerSequence::resize(int frames) {
  frame_count = frames;
  const std::size_t n = static_cast<std::size_t>(frames) * names.size();
  position_m.assign(n, Eigen::Vector3d::Zero());
  valid.assign(n, 0);
  residual_m.assign(n, -1.0f);
}

void MocapSequence::resize(int frames) {
  frame_count = frames;
  const std::size_t n = static_cast<std::size_t>(frames) * kJointCount;
  joint_in_world_m.assign(n, Eigen::Vector3d::Zero());
  valid.assign(n, 0);
}

MarkerSequence joints_as_markers(const MocapSequence& s) {
  MarkerSequence m;
  m.source = s.source;
  for (int j = 0; j < kJointCount; ++j) m.names.emplace_back(joint_name(joint_at(j)));
  m.rate_hz = s.rate_hz;
  m.first_frame = 1;
  m.resize(s.frame_count);
  m.position_m = s.joint_in_world_m;
  m.valid = s.valid;
  return m;
}

}  // namespace mvalign
