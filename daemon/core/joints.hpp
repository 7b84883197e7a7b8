// The canonical joint set (ARCHITECTURE.md): the paper's 12 joints, then head and neck.
// The order is the wire order (proto/mvalign.fbs JointId) and the column order of alignment.csv.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <utility>

namespace mvalign {

enum class Joint : std::uint8_t {
  kRShoulder = 0, kRElbow, kRWrist, kLShoulder, kLElbow, kLWrist,
  kRHip, kRKnee, kRAnkle, kLHip, kLKnee, kLAnkle,
  kHead, kNeck,
};
inline constexpr int kJointCount = 14;

constexpr int index(Joint j) { return static_cast<int>(j); }
constexpr Joint joint_at(int i) { return static_cast<Joint>(i); }

// Lower-case snake names as used in files: "r_shoulder", ..., "head", "neck".
std::string_view joint_name(Joint j);
std::optional<Joint> joint_from_name(std::string_view name);

// The same joint on the other side of the body (head and neck map to themselves).
Joint mirror(Joint j);
bool is_left(Joint j);
bool is_right(Joint j);

// A per-joint array of fixed-size Eigen vectors set to zero (Eigen's default constructor leaves
// them uninitialised, and `{}` does not help).
template <class Vector>
std::array<Vector, kJointCount> zero_per_joint() {
  std::array<Vector, kJointCount> a;
  a.fill(Vector::Zero());
  return a;
}

// Bones of the canonical skeleton, for drawing and bone-length checks.
inline constexpr std::array<std::pair<Joint, Joint>, 15> kBones = {{
    {Joint::kHead, Joint::kNeck},
    {Joint::kNeck, Joint::kRShoulder}, {Joint::kRShoulder, Joint::kRElbow},
    {Joint::kRElbow, Joint::kRWrist},
    {Joint::kNeck, Joint::kLShoulder}, {Joint::kLShoulder, Joint::kLElbow},
    {Joint::kLElbow, Joint::kLWrist},
    {Joint::kRHip, Joint::kRKnee}, {Joint::kRKnee, Joint::kRAnkle},
    {Joint::kLHip, Joint::kLKnee}, {Joint::kLKnee, Joint::kLAnkle},
    {Joint::kRHip, Joint::kLHip},
    {Joint::kRShoulder, Joint::kLShoulder},
    {Joint::kRShoulder, Joint::kRHip}, {Joint::kLShoulder, Joint::kLHip},  // the trunk's sides
}};

}  // namespace mvalign
