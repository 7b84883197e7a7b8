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

namespace mvalign {
namespace {

// One frame of MediaPipe Pose landmarks as protobuf's JSON mapping writes it: landmark i at
// (0.01 i, 0.02 i) of the image, visibility 0.9, except landmark 16 (right wrist) at 0.1.
std::string mediapipe_frame() {
  std::string s = "{\"landmark\": [";
  for (int i = 0; i < 33; ++i)
    s += std::string(i ? ", " : "") + "{\"x\": " + std::to_string(0.01 * i) + ", \"y\": " + std::to_string(0.02 * i) +
         ", \"z\": -0.1, \"visibility\": " + (i == 16 ? "0.1" : "0.9") + "}";
  return s + "]}";
}

TEST(MediaPipeJson, ReadsArraysAndJsonLinesInPixels) {
  const fs::path dir = fs::temp_directory_path() / "mvalign_mediapipe_test";
  fs::create_directories(dir);
  std::ofstream(dir / "pose.json") << "[" << mediapipe_frame() << ", {}, " << mediapipe_frame() << "]";
  std::ofstream(dir / "pose.jsonl") << mediapipe_frame() << "\n\n{\"landmark\": []}\n" << mediapipe_frame() << "\n";
  KeypointReadOptions o;
  o.image_width_px = 1000;
  o.image_height_px = 500;
  o.rate_hz = 30;
  for (const char* name : {"pose.json", "pose.jsonl"}) {
    EXPECT_EQ(guess_file_kind(dir / name), FileKind::kKeypoints);
    ASSERT_TRUE(keypoint_format_of(dir / name));
    EXPECT_EQ(keypoint_format_of(dir / name)->name, "MediaPipe pose landmarks JSON");
    Result<KeypointSequence> k = load_keypoints(dir / name, o);
    ASSERT_TRUE(k) << k.status().message();
    ASSERT_EQ(k->frame_count(), 3);
    EXPECT_EQ(k->frame_index[2], 2);
    EXPECT_EQ(k->layout, "mediapipe33");
    EXPECT_EQ(k->image_width_px, 1000);
    EXPECT_DOUBLE_EQ(k->rate_hz, 30);
    // Right shoulder is landmark 12: (0.12 x 1000, 0.24 x 500); the neck the shoulders' mean.
    const Keypoint2& rs = k->keypoints[KeypointSequence::at(0, Joint::kRShoulder)];
    EXPECT_NEAR(rs.x_px, 120, 1e-3);
    EXPECT_NEAR(rs.y_px, 120, 1e-3);
    EXPECT_FLOAT_EQ(rs.confidence, 0.9f);
    EXPECT_NEAR(k->keypoints[KeypointSequence::at(0, Joint::kNeck)].x_px, 115, 1e-3);
    EXPECT_FLOAT_EQ(k->keypoints[KeypointSequence::at(0, Joint::kRWrist)].confidence, 0.1f);
    EXPECT_FALSE(k->has(1, Joint::kHead)) << "an empty frame has no detection";
    EXPECT_EQ(k->person_count[1], 0);
  }
  // Normalised coordinates need the image size; a wrong landmark count is named.
  Result<KeypointSequence> no_size = load_keypoints(dir / "pose.json", {});
  ASSERT_FALSE(no_size);
  EXPECT_NE(no_size.status().message().find("give the image size"), std::string::npos);
  std::ofstream(dir / "short.jsonl") << "{\"landmark\": [{\"x\": 0.1, \"y\": 0.2}]}\n";
  Result<KeypointSequence> short_list = load_keypoints(dir / "short.jsonl", o);
  ASSERT_FALSE(short_list);
  EXPECT_NE(short_list.status().message().find("frame 0: 1 landmarks, MediaPipe Pose has 33"), std::string::npos) << short_list.status().message();
  std::ofstream(dir / "broken.jsonl") << mediapipe_frame() << "\n{\"landmark\": [\n";
  Result<KeypointSequence> broken = load_keypoints(dir / "broken.jsonl", o);
  ASSERT_FALSE(broken);
  EXPECT_NE(broken.status().message().find("line 2"), std::string::npos) << broken.status().message();
  fs::remove_all(dir);
}

TEST(KeypointFormats, EachFormatIsRecognisedAndAnythingElseIsNamed) {
  const fs::path dir = fs::temp_directory_path() / "mvalign_formats_test";
  fs::create_directories(dir / "openpose");
  std::ofstream(dir / "openpose" / "f_000000000000_keypoints.json") << "{\"people\": []}";
  std::ofstream(dir / "k.csv") << "frame,head_x,head_y,head_c\n0,1,2,0.5\n";
  std::ofstream(dir / "notes.txt") << "hello";
  EXPECT_EQ(keypoint_format_of(dir / "openpose")->name, "OpenPose JSON");
  EXPECT_EQ(keypoint_format_of(dir / "k.csv")->name, "keypoints CSV");
  EXPECT_EQ(keypoint_format_of(dir / "notes.txt"), nullptr);
  // A CSV of one comment line without a newline is told apart (this used to loop for ever).
  std::ofstream(dir / "comment.csv") << "# only a comment";
  EXPECT_EQ(guess_file_kind(dir / "comment.csv"), FileKind::kPointCsv);
  EXPECT_FALSE(load_markers(dir / "comment.csv")) << "and its reader says what is wrong";
  Result<KeypointSequence> none = load_keypoints(dir / "notes.txt");
  ASSERT_FALSE(none);
  EXPECT_NE(none.status().message().find("expected a keypoints .csv"), std::string::npos) << none.status().message();
  EXPECT_NE(none.status().message().find("MediaPipe"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mvalign
