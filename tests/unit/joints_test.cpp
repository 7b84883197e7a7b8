#include <gtest/gtest.h>

#include "core/joints.hpp"
#include "core/keypoint_layouts.hpp"

namespace mvalign {
namespace {

TEST(Joints, NamesRoundTripInWireOrder) {
  EXPECT_EQ(joint_name(Joint::kRShoulder), "r_shoulder");
  EXPECT_EQ(joint_name(Joint::kNeck), "neck");
  for (int i = 0; i < kJointCount; ++i) EXPECT_EQ(joint_from_name(joint_name(joint_at(i))), joint_at(i));
  EXPECT_FALSE(joint_from_name("nose").has_value());
}

TEST(Joints, MirrorSwapsSidesAndIsAnInvolution) {
  EXPECT_EQ(mirror(Joint::kRShoulder), Joint::kLShoulder);
  EXPECT_EQ(mirror(Joint::kLAnkle), Joint::kRAnkle);
  EXPECT_EQ(mirror(Joint::kHead), Joint::kHead);
  for (int i = 0; i < kJointCount; ++i) {
    const Joint j = joint_at(i);
    EXPECT_EQ(mirror(mirror(j)), j);
    EXPECT_EQ(is_left(j), is_right(mirror(j))) << joint_name(j);
    // Names agree with sides.
    if (is_left(j)) {
      EXPECT_EQ(joint_name(j)[0], 'l');
    }
    if (is_right(j)) {
      EXPECT_EQ(joint_name(j)[0], 'r');
    }
  }
}

// Each layout's table against the layout's published point names.
struct Expect { const char* layout; Joint joint; std::vector<int> sources; };

TEST(KeypointLayouts, TablesMatchPublishedIndices) {
  const std::vector<Expect> cases = {
      {"body25", Joint::kRWrist, {4}},        {"body25", Joint::kLAnkle, {14}},
      {"body25", Joint::kNeck, {1}},          {"body25", Joint::kHead, {0}},
      {"body25b", Joint::kRShoulder, {6}},    {"body25b", Joint::kLKnee, {13}},
      {"body25b", Joint::kNeck, {5, 6}},      {"coco17", Joint::kRAnkle, {16}},
      {"coco18", Joint::kLHip, {11}},         {"coco18", Joint::kNeck, {1}},
      {"mediapipe33", Joint::kRWrist, {16}},  {"mediapipe33", Joint::kLHip, {23}},
      {"h36m17", Joint::kRKnee, {2}},         {"h36m17", Joint::kLWrist, {13}},
      {"panoptic19", Joint::kNeck, {0}},      {"panoptic19", Joint::kRShoulder, {9}},
      {"panoptic19", Joint::kLAnkle, {8}},
  };
  for (const Expect& e : cases) {
    const KeypointLayout* l = find_keypoint_layout(e.layout);
    ASSERT_NE(l, nullptr) << e.layout;
    const auto& s = l->sources[static_cast<std::size_t>(index(e.joint))];
    std::vector<int> got;
    for (auto i : s)
      if (i >= 0) got.push_back(i);
    EXPECT_EQ(got, e.sources) << e.layout << " " << joint_name(e.joint);
  }
  for (const KeypointLayout& l : keypoint_layouts())
    for (const auto& s : l.sources)
      for (auto i : s) EXPECT_LT(i, l.point_count) << l.name;
}

TEST(KeypointLayouts, MeanJointNeedsBothSources) {
  const KeypointLayout* l = find_keypoint_layout("coco17");
  std::vector<float> xyc(17 * 3, 0.0f);
  xyc[5 * 3 + 0] = 100; xyc[5 * 3 + 1] = 50; xyc[5 * 3 + 2] = 0.8f;   // left shoulder
  xyc[6 * 3 + 0] = 140; xyc[6 * 3 + 1] = 54; xyc[6 * 3 + 2] = 0.6f;   // right shoulder
  Keypoint2 neck = map_keypoint(*l, xyc.data(), Joint::kNeck);
  EXPECT_FLOAT_EQ(neck.x_px, 120);
  EXPECT_FLOAT_EQ(neck.y_px, 52);
  EXPECT_FLOAT_EQ(neck.confidence, 0.6f);
  xyc[6 * 3 + 2] = 0;  // right shoulder missing -> neck missing, not half a neck
  EXPECT_EQ(map_keypoint(*l, xyc.data(), Joint::kNeck).confidence, 0);
}

TEST(KeypointLayouts, TellsBody25FromBody25B) {
  // BODY_25: neck (1) midway between shoulders (2, 5).
  std::vector<float> b25(25 * 3, 0.0f);
  auto put = [](std::vector<float>& v, int i, float x, float y) { v[3 * i] = x; v[3 * i + 1] = y; v[3 * i + 2] = 0.9f; };
  put(b25, 1, 100, 100); put(b25, 2, 80, 101); put(b25, 5, 120, 99);
  EXPECT_EQ(guess_25_point_layout(b25)->name, "body25");
  // BODY_25B: 1, 2 are the eyes, 5 the left shoulder.
  std::vector<float> b25b(25 * 3, 0.0f);
  put(b25b, 1, 104, 40); put(b25b, 2, 96, 40); put(b25b, 5, 125, 100);
  EXPECT_EQ(guess_25_point_layout(b25b)->name, "body25b");
  EXPECT_EQ(guess_25_point_layout(std::vector<float>(75, 0.0f)), nullptr);
}

}  // namespace
}  // namespace mvalign
