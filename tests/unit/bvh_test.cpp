#include <gtest/gtest.h>

#include "formats/bvh.hpp"

namespace mvalign {
namespace {

TEST(Bvh, ForwardKinematicsFollowsChannelOrder) {
  const std::string text = R"(HIERARCHY
ROOT A
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT B
  {
    OFFSET 1 0 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.01
1 2 3 90 0 0 90 0 0
0 0 0 0 0 0 0 0 0
)";
  Result<BvhFile> bvh = parse_bvh(text, "t.bvh");
  ASSERT_TRUE(bvh) << bvh.status().message();
  ASSERT_EQ(bvh->joints.size(), 2u);
  EXPECT_EQ(bvh->channel_count, 9);
  EXPECT_EQ(bvh->frame_count, 2);
  const auto p = bvh_forward_kinematics(*bvh, 0);
  ASSERT_EQ(p.size(), 3u);  // two joints + one end site
  EXPECT_LT((p[0] - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  EXPECT_LT((p[1] - Eigen::Vector3d(1, 3, 3)).norm(), 1e-12);  // Rz(90) (1,0,0)
  EXPECT_LT((p[2] - Eigen::Vector3d(1, 3, 4)).norm(), 1e-12);  // Rz(90) Rx(90) (0,1,0)
  const auto rest = bvh_forward_kinematics(*bvh, 1);
  EXPECT_LT((rest[2] - Eigen::Vector3d(1, 1, 0)).norm(), 1e-12);
}

std::string two_rotations(const char* order) {
  return std::string("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 2 ") + order +
         "\n JOINT B\n {\n  OFFSET 1 0 0\n  CHANNELS 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n90 90\n";
}

TEST(Bvh, RotationsComposeOutermostFirst) {
  Result<BvhFile> xy = parse_bvh(two_rotations("Xrotation Yrotation"), "xy.bvh");
  Result<BvhFile> yx = parse_bvh(two_rotations("Yrotation Xrotation"), "yx.bvh");
  ASSERT_TRUE(xy && yx);
  // Rx(90) Ry(90) (1,0,0) = (0,1,0); Ry(90) Rx(90) (1,0,0) = (0,0,-1).
  EXPECT_LT((bvh_forward_kinematics(*xy, 0)[1] - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  EXPECT_LT((bvh_forward_kinematics(*yx, 0)[1] - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
}

// A minimal humanoid in centimetres, Y up, with the Mixamo-style names.
std::string humanoid() {
  std::string s = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n";
  auto chain = [&](const std::vector<std::pair<std::string, std::string>>& joints) {
    for (const auto& [name, offset] : joints) s += " JOINT " + name + "\n {\n OFFSET " + offset + "\n CHANNELS 3 Zrotation Xrotation Yrotation\n";
    s += " End Site\n {\n OFFSET 0 10 0\n }\n";
    for (std::size_t i = 0; i < joints.size(); ++i) s += " }\n";
  };
  chain({{"Spine", "0 20 0"}, {"Neck", "0 35 0"}, {"Head", "0 10 0"}});
  chain({{"LeftArm", "18 50 0"}, {"LeftForeArm", "28 0 0"}, {"LeftHand", "25 0 0"}});
  chain({{"RightArm", "-18 50 0"}, {"RightForeArm", "-28 0 0"}, {"RightHand", "-25 0 0"}});
  chain({{"LeftUpLeg", "9 -5 0"}, {"LeftLeg", "0 -44 0"}, {"LeftFoot", "0 -42 0"}});
  chain({{"RightUpLeg", "-9 -5 0"}, {"RightLeg", "0 -44 0"}, {"RightFoot", "0 -42 0"}});
  s += "}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n0 100 0 0 0 0";
  for (int i = 0; i < 15; ++i) s += " 0 0 0";
  return s + "\n";
}

TEST(Bvh, MapsNamedJointsToCanonicalMetresZUp) {
  Result<BvhFile> bvh = parse_bvh(humanoid(), "h.bvh");
  ASSERT_TRUE(bvh) << bvh.status().message();
  Result<MocapSequence> m = bvh_to_mocap(*bvh, "h.bvh");
  ASSERT_TRUE(m) << m.status().message();
  EXPECT_EQ(m->source.units, "cm");
  EXPECT_NEAR(m->rate_hz, 30.0, 1e-3);
  // Left hip: (9, 95, 0) cm Y-up -> (0.09, 0, 0.95) m Z-up.
  EXPECT_LT((m->pos(0, Joint::kLHip) - Eigen::Vector3d(0.09, 0, 0.95)).norm(), 1e-9);
  EXPECT_LT((m->pos(0, Joint::kRWrist) - Eigen::Vector3d(-0.71, 0, 1.50)).norm(), 1e-9);
  // Head: halfway between the Head joint (1.65 m) and its end site (1.75 m).
  EXPECT_NEAR(m->pos(0, Joint::kHead).z(), 1.70, 1e-9);
  // Stated units win over the guess.
  Result<MocapSequence> mm = bvh_to_mocap(*bvh, "h.bvh", {.units = "mm"});
  ASSERT_TRUE(mm);
  EXPECT_NEAR(mm->pos(0, Joint::kLHip).z(), 0.095, 1e-9);
}

TEST(Bvh, MissingJointsAreNamedAndOverridesHelp) {
  std::string text = humanoid();
  const std::size_t at = text.find("LeftFoot");
  text.replace(at, 8, "LeftPaw_");
  Result<BvhFile> bvh = parse_bvh(text, "paw.bvh");
  ASSERT_TRUE(bvh);
  Result<MocapSequence> m = bvh_to_mocap(*bvh, "paw.bvh");
  ASSERT_FALSE(m);
  EXPECT_NE(m.status().message().find("l_ankle"), std::string::npos) << m.status().message();
  BvhReadOptions o;
  o.joint_names["l_ankle"] = "LeftPaw_";
  EXPECT_TRUE(bvh_to_mocap(*bvh, "paw.bvh", o));
  o.joint_names["l_ankle"] = "NoSuchJoint";
  EXPECT_FALSE(bvh_to_mocap(*bvh, "paw.bvh", o));
}

TEST(Bvh, ErrorsNameTheLine) {
  Result<BvhFile> r = parse_bvh("HIERARCHY\nROOT A\n{\n OFFSET 0 0 x\n}\n", "bad.bvh");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().message().rfind("bad.bvh:4:", 0), 0u) << r.status().message();
  const std::string truncated = two_rotations("Xrotation Yrotation").substr(0, 90);
  EXPECT_FALSE(parse_bvh(truncated, "cut.bvh"));
  Result<BvhFile> short_motion = parse_bvh("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n1 2\n", "s.bvh");
  ASSERT_FALSE(short_motion);
  EXPECT_NE(short_motion.status().message().find("ends after 2 of 3 frames"), std::string::npos) << short_motion.status().message();
}

}  // namespace
}  // namespace mvalign
