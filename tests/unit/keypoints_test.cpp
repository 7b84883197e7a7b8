#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "formats/keypoints_csv.hpp"
#include "formats/load.hpp"
#include "formats/openpose_json.hpp"

namespace mvalign {
namespace {

namespace fs = std::filesystem;

// One BODY_25 person as OpenPose writes it, point i at (10 i, 20 i) with confidence 0.5,
// except point 4 (right wrist) undetected.
std::string body25_person(float dx) {
  std::string kp;
  for (int i = 0; i < 25; ++i) {
    const float c = i == 4 ? 0.0f : 0.5f;
    kp += (i ? "," : "") + std::to_string(10 * i + dx) + "," + std::to_string(20 * i) + "," + std::to_string(c);
  }
  return "{\"person_id\":[-1],\"pose_keypoints_2d\":[" + kp + "],\"face_keypoints_2d\":[]}";
}

TEST(OpenPose, FrameNumbersComeFromTheLastNumberInTheName) {
  EXPECT_EQ(frame_number_from_name("cam01.0012"), 12);
  EXPECT_EQ(frame_number_from_name("video_000000000345_keypoints"), 345);
  EXPECT_EQ(frame_number_from_name("keypoints"), -1);
}

TEST(OpenPose, ParsesPeopleAndRejectsBadShapes) {
  Result<OpenPoseFrame> f = parse_openpose_frame("{\"version\":1.3,\"people\":[" + body25_person(0) + "]}", "f.json");
  ASSERT_TRUE(f) << f.status().message();
  ASSERT_EQ(f->people.size(), 1u);
  EXPECT_EQ(f->people[0].size(), 75u);
  EXPECT_FALSE(parse_openpose_frame("{\"people\":[{\"pose_keypoints_2d\":[1,2]}]}", "g.json"));
  Result<OpenPoseFrame> bad = parse_openpose_frame("{\"people\": 3}", "h.json");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find("h.json"), std::string::npos);
}

TEST(OpenPose, ReadsAFolderInFrameOrderAndKeepsTheMainPerson) {
  const fs::path dir = fs::temp_directory_path() / "mvalign_openpose_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Two people per frame: a weak duplicate first, then the performer.
  for (int i : {0, 1, 2}) {
    std::string weak;
    for (int k = 0; k < 25; ++k) weak += (k ? "," : "") + std::string("1,1,0.05");
    std::ofstream(dir / ("clip_" + std::to_string(i) + "_keypoints.json"))
        << "{\"version\":1.3,\"people\":[{\"person_id\":[-1],\"pose_keypoints_2d\":[" << weak << "]},"
        << body25_person(static_cast<float>(i)) << "]}";
  }
  Result<KeypointSequence> seq = load_keypoints(dir, {.layout = "body25", .rate_hz = 30});
  ASSERT_TRUE(seq) << seq.status().message();
  ASSERT_EQ(seq->frame_count(), 3);
  EXPECT_EQ(seq->frame_index, (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(seq->layout, "body25");
  EXPECT_EQ(seq->person_count[0], 2);
  // BODY_25 r_shoulder is point 2: (20 + frame, 40).
  const Keypoint2& rs = seq->keypoints[KeypointSequence::at(1, Joint::kRShoulder)];
  EXPECT_FLOAT_EQ(rs.x_px, 21);
  EXPECT_FLOAT_EQ(rs.y_px, 40);
  EXPECT_FALSE(seq->has(0, Joint::kRWrist)) << "undetected stays missing, not a zero point";
  // A stated layout of the wrong size is refused.
  EXPECT_FALSE(load_keypoints(dir, {.layout = "coco17"}));
  fs::remove_all(dir);
}

TEST(KeypointsCsv, RoundTrip) {
  KeypointSequence k;
  k.rate_hz = 50;
  for (int r = 0; r < 4; ++r) {
    k.frame_index.push_back(10 + r);
    k.person_count.push_back(1);
    for (int j = 0; j < kJointCount; ++j)
      k.keypoints.push_back(j == 3 && r == 2 ? Keypoint2{} : Keypoint2{100.5f + j, 200.25f + r, 0.75f});
  }
  Result<KeypointSequence> back = parse_keypoints_csv(write_keypoints_csv(k), "k.csv");
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_EQ(back->rate_hz, 50);
  EXPECT_EQ(back->frame_index, k.frame_index);
  for (std::size_t i = 0; i < k.keypoints.size(); ++i) {
    EXPECT_NEAR(back->keypoints[i].x_px, k.keypoints[i].x_px, 1e-3);
    EXPECT_NEAR(back->keypoints[i].confidence, k.keypoints[i].confidence, 1e-4);
  }
  Result<KeypointSequence> bad = parse_keypoints_csv("frame,nose_x\n1,2\n", "n.csv");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find("nose_x"), std::string::npos);
}

}  // namespace
}  // namespace mvalign
