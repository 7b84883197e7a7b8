#include "core/joints.hpp"

namespace mvalign {
namespace {
constexpr std::array<std::string_view, kJointCount> kNames = {
    "r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow", "l_wrist",
    "r_hip",      "r_knee",  "r_ankle", "l_hip",      "l_knee",  "l_ankle",
    "head",       "neck"};
}  // namespace

std::string_view joint_name(Joint j) { return kNames[static_cast<std::size_t>(index(j))]; }

std::optional<Joint> joint_from_name(std::string_view name) {
  for (int i = 0; i < kJointCount; ++i)
    if (kNames[static_cast<std::size_t>(i)] == name) return joint_at(i);
  return std::nullopt;
}

bool is_right(Joint j) {
  const int i = index(j);
  return i <= index(Joint::kRWrist) || (i >= index(Joint::kRHip) && i <= index(Joint::kRAnkle));
}
bool is_left(Joint j) { return j != Joint::kHead && j != Joint::kNeck && !is_right(j); }

Joint mirror(Joint j) {
  if (j == Joint::kHead || j == Joint::kNeck) return j;
  // Right and left blocks of three are adjacent: r_* at 0-2 / 6-8, l_* at 3-5 / 9-11.
  const int i = index(j);
  return joint_at(is_right(j) ? i + 3 : i - 3);
}

}  // namespace mvalign
