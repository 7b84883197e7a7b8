#include "formats/joint_names.hpp"

#include <vector>

namespace mvalign {
namespace {

// First alias present wins, so the more specific names come first: "RightArm" is the shoulder
// joint where "RightShoulder" is the clavicle (Mixamo, cgspeed CMU); CMU's 131 set and
// OpenPose-style point sets have only "RightShoulder"/"RShoulder" for the shoulder joint.
// OptiTrack Motive's bones (RUArm, RFArm, RShin; BVH naming: rShldr) are named by the segment,
// whose origin is the joint at its proximal end; its "RShoulder" is the clavicle, which the
// canonical name "r_shoulder" matches first: the NatNet bridge names Motive's shoulders itself.
struct Alias { Joint joint; std::vector<std::string_view> names; };
const std::vector<Alias>& aliases() {
  static const std::vector<Alias> kAliases = {
      {Joint::kRShoulder, {"r_shoulder", "RightArm", "UpperArm_R", "RightUpperArm", "R_UpperArm", "RUArm", "RShldr", "RShoulder", "RightShoulder", "Shoulder_R", "RSJC"}},
      {Joint::kRElbow, {"r_elbow", "RightForeArm", "LowerArm_R", "RightLowerArm", "R_Forearm", "RFArm", "RightElbow", "RElbow", "Elbow_R", "REJC"}},
      {Joint::kRWrist, {"r_wrist", "RightHand", "Hand_R", "RightWrist", "RWrist", "R_Hand", "Wrist_R", "RWJC"}},
      {Joint::kLShoulder, {"l_shoulder", "LeftArm", "UpperArm_L", "LeftUpperArm", "L_UpperArm", "LUArm", "LShldr", "LShoulder", "LeftShoulder", "Shoulder_L", "LSJC"}},
      {Joint::kLElbow, {"l_elbow", "LeftForeArm", "LowerArm_L", "LeftLowerArm", "L_Forearm", "LFArm", "LeftElbow", "LElbow", "Elbow_L", "LEJC"}},
      {Joint::kLWrist, {"l_wrist", "LeftHand", "Hand_L", "LeftWrist", "LWrist", "L_Hand", "Wrist_L", "LWJC"}},
      {Joint::kRHip, {"r_hip", "RightUpLeg", "UpperLeg_R", "RightThigh", "RightHip", "RHip", "Thigh_R", "R_Thigh", "RHJC"}},
      {Joint::kRKnee, {"r_knee", "RightLeg", "LowerLeg_R", "RightShin", "RShin", "RightKnee", "RKnee", "R_Calf", "Knee_R", "RKJC"}},
      {Joint::kRAnkle, {"r_ankle", "RightFoot", "Foot_R", "RightAnkle", "RAnkle", "Ankle_R", "R_Foot", "RAJC"}},
      {Joint::kLHip, {"l_hip", "LeftUpLeg", "UpperLeg_L", "LeftThigh", "LeftHip", "LHip", "Thigh_L", "L_Thigh", "LHJC"}},
      {Joint::kLKnee, {"l_knee", "LeftLeg", "LowerLeg_L", "LeftShin", "LShin", "LeftKnee", "LKnee", "L_Calf", "Knee_L", "LKJC"}},
      {Joint::kLAnkle, {"l_ankle", "LeftFoot", "Foot_L", "LeftAnkle", "LAnkle", "Ankle_L", "L_Foot", "LAJC"}},
      {Joint::kHead, {"head", "HeadCenter", "Head_Center", "Nose"}},
      {Joint::kNeck, {"neck", "LowerNeck", "Neck1"}},
  };
  return kAliases;
}

}  // namespace

std::string normalise_joint_name(std::string_view n) {
  if (auto colon = n.rfind(':'); colon != std::string_view::npos) n.remove_prefix(colon + 1);
  std::string out;
  for (char c : n)
    if (c != '_' && c != ' ' && c != '-' && c != '.')
      out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  return out;
}

Result<std::array<int, kJointCount>> assign_joints_by_name(
    const std::function<int(std::string_view)>& find,
    const std::map<std::string, std::string>& overrides) {
  std::array<int, kJointCount> idx;
  idx.fill(-1);
  for (const auto& [canon, source_name] : overrides) {
    const auto j = joint_from_name(canon);
    if (!j) return invalid_argument("joint override names '" + canon + "', not a canonical joint");
    const int k = find(source_name);
    if (k < 0) return Status(ErrorCode::kNotFound, "joint override " + canon + "=" + source_name + ": no joint or point of that name");
    idx[static_cast<std::size_t>(index(*j))] = k;
  }
  for (const Alias& a : aliases()) {
    int& slot = idx[static_cast<std::size_t>(index(a.joint))];
    for (std::string_view n : a.names) {
      if (slot >= 0) break;
      slot = find(n);
    }
  }
  return idx;
}

std::string missing_joints(const std::array<int, kJointCount>& assignment) {
  std::string missing;
  for (int j = 0; j < kJointCount; ++j)
    if (assignment[static_cast<std::size_t>(j)] < 0)
      missing += (missing.empty() ? "" : ", ") + std::string(joint_name(joint_at(j)));
  return missing;
}

}  // namespace mvalign
