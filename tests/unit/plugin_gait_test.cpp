#include <gtest/gtest.h>

#include <map>

#include "app/daemon/marker_joints.hpp"
#include "formats/plugin_gait.hpp"

namespace mvalign {
namespace {

using Eigen::Vector3d;

// A standing Plug-in-Gait subject in metres, facing -y (so its left side is +x), up +z,
// moved rigidly frame by frame.
MarkerSequence standing_subject(int frames) {
  const std::map<std::string, Vector3d> base = {
      {"LASI", {0.12, -0.10, 1.00}},  {"RASI", {-0.12, -0.10, 1.00}}, {"LPSI", {0.05, 0.06, 1.03}},
      {"RPSI", {-0.05, 0.06, 1.03}}, {"LTHI", {0.15, -0.03, 0.75}}, {"RTHI", {-0.15, -0.03, 0.75}},
      {"LKNE", {0.14, -0.02, 0.52}},  {"RKNE", {-0.14, -0.02, 0.52}}, {"LTIB", {0.13, -0.01, 0.30}},
      {"RTIB", {-0.13, -0.01, 0.30}}, {"LANK", {0.12, 0.00, 0.09}},  {"RANK", {-0.12, 0.00, 0.09}},
      {"LSHO", {0.19, 0.00, 1.45}},  {"RSHO", {-0.19, 0.00, 1.45}}, {"LUPA", {0.24, 0.01, 1.28}},
      {"RUPA", {-0.24, 0.01, 1.28}}, {"LELB", {0.25, 0.02, 1.13}}, {"RELB", {-0.25, 0.02, 1.13}},
      {"LWRA", {0.25, -0.02, 0.88}},  {"LWRB", {0.22, 0.02, 0.88}}, {"RWRA", {-0.25, -0.02, 0.88}},
      {"RWRB", {-0.22, 0.02, 0.88}}, {"LFHD", {0.05, -0.09, 1.68}}, {"RFHD", {-0.05, -0.09, 1.68}},
      {"LBHD", {0.05, 0.08, 1.66}}, {"RBHD", {-0.05, 0.08, 1.66}}, {"C7", {0.0, 0.08, 1.50}},
      {"CLAV", {0.0, -0.07, 1.44}},   {"T10", {0.0, 0.11, 1.25}},   {"STRN", {0.0, -0.10, 1.27}},
  };
  MarkerSequence m;
  for (const auto& [name, p] : base) m.names.push_back("Subj:" + name);
  m.rate_hz = 100;
  m.first_frame = 1;
  m.resize(frames);
  for (int f = 0; f < frames; ++f) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.05 * f, Vector3d::UnitZ()).toRotationMatrix();
    const Vector3d t(0.01 * f, -0.02 * f, 0);
    int i = 0;
    for (const auto& [name, p] : base) {
      m.position_m[m.at(f, i)] = R * p + t;
      m.valid[m.at(f, i)] = 1;
      ++i;
    }
  }
  return m;
}

TEST(PluginGait, HipCentresFollowHarrington2007) {
  const MarkerSequence m = standing_subject(1);
  ASSERT_TRUE(has_plugin_gait_markers(m));
  Result<MocapSequence> s = plugin_gait_joints(m);
  ASSERT_TRUE(s) << s.status().message();
  // Pelvis frame: origin mid-ASIS, y to the left ASIS, x anterior (from mid-PSIS, made
  // perpendicular to y), z = x cross y; width 240 mm.
  const Vector3d origin(0, -0.10, 1.00);
  const Vector3d y(1, 0, 0);
  const Vector3d back = origin - Vector3d(0, 0.06, 1.03);
  const Vector3d x = (back - back.dot(y) * y).normalized();
  const Vector3d z = x.cross(y);
  const double pw = 240, pd = back.dot(x) * 1000;
  const Vector3d expected = origin + (-0.24 * pd - 9.9) / 1000 * x + (0.33 * pw + 7.3) / 1000 * y + (-0.30 * pw - 10.9) / 1000 * z;
  EXPECT_LT((s->pos(0, Joint::kLHip) - expected).norm(), 1e-12);
  EXPECT_NEAR(s->pos(0, Joint::kLHip).x(), -s->pos(0, Joint::kRHip).x(), 1e-12);
  EXPECT_LT(s->pos(0, Joint::kLHip).z(), 1.0) << "hip centres lie below the ASIS";
}

TEST(PluginGait, KneeCentreSatisfiesTheChordConstruction) {
  const MarkerSequence m = standing_subject(1);
  const PluginGaitOptions o;
  Result<MocapSequence> s = plugin_gait_joints(m, o);
  ASSERT_TRUE(s);
  const Vector3d kne(0.14, -0.02, 0.52), thi(0.15, -0.03, 0.75);
  const Vector3d kjc = s->pos(0, Joint::kLKnee), hjc = s->pos(0, Joint::kLHip);
  EXPECT_NEAR((kjc - kne).norm(), o.knee_width_m / 2 + o.marker_radius_m, 1e-12);
  EXPECT_NEAR((kjc - kne).dot(kjc - hjc), 0, 1e-12);
  EXPECT_NEAR((thi - kne).cross(hjc - kne).dot(kjc - kne), 0, 1e-12) << "in the plane of THI, HJC, KNE";
  EXPECT_LT(kjc.x(), kne.x()) << "medial of the lateral knee marker";
}

TEST(PluginGait, BoneLengthsAreConstantUnderRigidMotion) {
  Result<MocapSequence> s = plugin_gait_joints(standing_subject(30));
  ASSERT_TRUE(s);
  for (const auto& [a, b] : kBones) {
    const double l0 = (s->pos(0, a) - s->pos(0, b)).norm();
    for (int f = 1; f < s->frame_count; ++f) EXPECT_NEAR((s->pos(f, a) - s->pos(f, b)).norm(), l0, 1e-9);
  }
}

TEST(PluginGait, GapsMakeJointsMissingAndMissingMarkersAreNamed) {
  MarkerSequence m = standing_subject(3);
  const int lank = m.find("Subj:LANK");
  ASSERT_GE(lank, 0);
  m.valid[m.at(1, lank)] = 0;
  Result<MocapSequence> s = plugin_gait_joints(m);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->has(0, Joint::kLAnkle));
  EXPECT_FALSE(s->has(1, Joint::kLAnkle));
  EXPECT_TRUE(s->has(1, Joint::kLKnee));
  m.names[static_cast<std::size_t>(lank)] = "Subj:XXXX";
  Result<MocapSequence> r = markers_to_mocap(m);
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("Plug-in-Gait"), std::string::npos);
}

TEST(PluginGait, JointCentresByNameTakePrecedence) {
  MarkerSequence m;
  for (int j = 0; j < kJointCount; ++j) m.names.emplace_back(joint_name(joint_at(j)));
  m.rate_hz = 50;
  m.resize(2);
  for (std::size_t k = 0; k < m.valid.size(); ++k) { m.valid[k] = 1; m.position_m[k] = Vector3d::Constant(static_cast<double>(k)); }
  Result<MocapSequence> s = markers_to_mocap(m);
  ASSERT_TRUE(s) << s.status().message();
  EXPECT_EQ(s->pos(1, Joint::kNeck), Vector3d::Constant(kJointCount + 13));
}

// A live stream of the subject's markers alone (names with the first frame only), as a bridge
// sends a Plug-in-Gait marker set: each frame gets the joints the file path computes.
TEST(MarkerJoints, FramesOfMarkersAloneGetThePluginGaitJoints) {
  MarkerSequence m = standing_subject(4);
  const int lwra = m.find("Subj:LWRA");
  m.valid[m.at(2, lwra)] = 0;  // lost in frame 2
  Result<MocapSequence> truth = plugin_gait_joints(m);
  ASSERT_TRUE(truth);
  auto frame = [&](int f) {
    MocapFrame out;
    out.frame_number = f;
    out.occluded.fill(true);
    for (int i = 0; i < m.marker_count(); ++i)
      out.markers.push_back({m.position_m[m.at(f, i)].cast<float>(), 0.001f, m.valid[m.at(f, i)] == 0});
    if (f == 0) out.marker_names = m.names;
    return out;
  };
  MarkerJoints joints;
  EXPECT_TRUE(truth->has(1, Joint::kLWrist) && !truth->has(2, Joint::kLWrist));
  for (int f = 0; f < 4; ++f) {
    std::optional<MocapFrame> got = joints.joints_for(frame(f), "bridge-qtm");
    ASSERT_TRUE(got) << "frame " << f;
    for (int k = 0; k < kJointCount; ++k) {
      const Joint j = joint_at(k);
      ASSERT_EQ(got->occluded[k], !truth->has(f, j)) << joint_name(j) << " frame " << f;
      if (got->occluded[k]) continue;
      EXPECT_LT((got->joint_in_world_m[k].cast<double>() - truth->pos(f, j)).norm(), 1e-6) << joint_name(j);
    }
  }
  MocapFrame own = frame(1);  // a frame with joints of its own is left as it is
  own.occluded[0] = false;
  EXPECT_FALSE(joints.joints_for(own, "bridge-qtm"));
  EXPECT_FALSE(joints.joints_for(frame(1), "another-bridge")) << "no names from that source yet";
  MocapFrame other = frame(0);  // names that are no Plug-in-Gait set
  for (std::string& n : other.marker_names) n += "_x";
  EXPECT_FALSE(joints.joints_for(other, "third"));
  MocapFrame short_frame = frame(1);
  short_frame.markers.pop_back();
  EXPECT_FALSE(joints.joints_for(short_frame, "bridge-qtm")) << "a frame of fewer markers than names";
  EXPECT_EQ(joints.frames_filled(), 4);
}

}  // namespace
}  // namespace mvalign
