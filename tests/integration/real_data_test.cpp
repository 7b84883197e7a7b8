// Real recordings from ../shared/data (not in the repository). Each test skips with a message
// when the folder is absent, as in a user's fresh clone.
#include <gtest/gtest.h>

#include "integration/real_data.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <optional>

#include "align/pipeline/offline_aligner.hpp"
#include "align/triangulate.hpp"
#include "app/daemon/marker_joints.hpp"
#include "formats/bvh.hpp"
#include "formats/c3d.hpp"
#include "formats/calibration.hpp"
#include "formats/load.hpp"
#include "formats/file_bytes.hpp"
#include "formats/openpose_json.hpp"
#include "formats/plugin_gait.hpp"

namespace mvalign {
namespace {

namespace fs = std::filesystem;

using testing::data_dir;

#define REQUIRE_DATA(rel)                                                                          \
  const fs::path path = data_dir() / (rel);                                                        \
  if (!fs::exists(path)) GTEST_SKIP() << "real data not found at " << path                          \
                                      << " (set MVALIGN_DATA_DIR or place ../shared/data beside the checkout)"

struct C3dExpect { const char* file; int frames; double rate_hz; int markers; const char* first_label; const char* last_label; };

TEST(RealC3d, EveryFileLoadsWithItsFrameCountRateAndLabels) {
  REQUIRE_DATA("mocap/c3d");
  const C3dExpect expected[] = {
      {"kinematics_tennis_serve.c3d", 1092, 50.0, 39, "Derrick:C7", "Derrick:T10"},
      {"walk.c3d", 221, 100.0, 96, "PELO", "RAJC"},
      {"c3d_sample.c3d", 675, 100.0, 22, "c7", "l met"},
      {"kinematics_racing_propulsion.c3d", 700, 69.9926, 41, "Probe1", "GloveR3"},
  };
  int seen = 0;
  for (const auto& e : fs::directory_iterator(path)) seen += e.path().extension() == ".c3d";
  EXPECT_EQ(seen, 4) << "a new C3D file appeared in the data folder: add its expectation here";
  for (const C3dExpect& x : expected) {
    SCOPED_TRACE(x.file);
    Result<C3dFile> f = read_c3d(path / x.file);
    ASSERT_TRUE(f) << f.status().message();
    EXPECT_EQ(f->markers.frame_count, x.frames);
    EXPECT_NEAR(f->markers.rate_hz, x.rate_hz, 1e-3);
    ASSERT_EQ(f->markers.marker_count(), x.markers);
    EXPECT_EQ(f->markers.names.front(), x.first_label);
    EXPECT_EQ(f->markers.names.back(), x.last_label);
    EXPECT_TRUE(f->markers.source.warnings.empty());
  }
}

TEST(RealC3d, WalkAnalogChannelsAreSkippedSafely) {
  REQUIRE_DATA("mocap/c3d/walk.c3d");
  Result<C3dFile> f = read_c3d(path);
  ASSERT_TRUE(f) << f.status().message();
  EXPECT_EQ(f->analog_channels, 248);
  EXPECT_NEAR(f->analog_rate_hz, 2000, 1e-6);
  // Markers are in metres after conversion: the pelvis sits about a metre up.
  const int lasi = f->markers.find("LASI");
  ASSERT_GE(lasi, 0);
  int valid = 0;
  for (int fr = 0; fr < f->markers.frame_count; ++fr)
    if (f->markers.valid[f->markers.at(fr, lasi)]) {
      ++valid;
      EXPECT_GT(f->markers.position_m[f->markers.at(fr, lasi)].z(), 0.6);
      EXPECT_LT(f->markers.position_m[f->markers.at(fr, lasi)].z(), 1.3);
    }
  EXPECT_GT(valid, 100);
}

TEST(RealC3d, TennisServeJointsHaveConstantBoneLengths) {
  REQUIRE_DATA("mocap/c3d/kinematics_tennis_serve.c3d");
  Result<MocapSequence> s = load_mocap(path);
  ASSERT_TRUE(s) << s.status().message();
  ASSERT_EQ(s->frame_count, 1092);
  // Long bones of the limbs, measured joint centre to joint centre.
  const std::pair<Joint, Joint> bones[] = {
      {Joint::kRHip, Joint::kRKnee}, {Joint::kLHip, Joint::kLKnee}, {Joint::kRKnee, Joint::kRAnkle},
      {Joint::kLKnee, Joint::kLAnkle}, {Joint::kRShoulder, Joint::kRElbow}, {Joint::kLShoulder, Joint::kLElbow},
      {Joint::kRElbow, Joint::kRWrist}, {Joint::kLElbow, Joint::kLWrist}, {Joint::kRHip, Joint::kLHip}};
  for (const auto& [a, b] : bones) {
    std::vector<double> len;
    for (int f = 0; f < s->frame_count; ++f)
      if (s->has(f, a) && s->has(f, b)) len.push_back((s->pos(f, a) - s->pos(f, b)).norm());
    ASSERT_GT(len.size(), 1000u) << joint_name(a) << "-" << joint_name(b);
    const double mean = std::accumulate(len.begin(), len.end(), 0.0) / static_cast<double>(len.size());
    double var = 0;
    for (double l : len) var += (l - mean) * (l - mean);
    const double sd_mm = std::sqrt(var / static_cast<double>(len.size())) * 1000;
    // Robust spread: 1.4826 x median absolute deviation (equals the sd for Gaussian noise),
    // insensitive to the few frames of the serve where skin markers slide most.
    std::vector<double> dev = len;
    std::nth_element(dev.begin(), dev.begin() + static_cast<long>(dev.size() / 2), dev.end());
    const double median = dev[dev.size() / 2];
    for (double& d : dev) d = std::abs(d - median);
    std::nth_element(dev.begin(), dev.begin() + static_cast<long>(dev.size() / 2), dev.end());
    const double robust_mm = 1.4826 * dev[dev.size() / 2] * 1000;
    std::printf("  %-10s - %-10s  mean %6.1f mm  sd %4.1f mm  robust spread %4.1f mm\n", std::string(joint_name(a)).c_str(),
                std::string(joint_name(b)).c_str(), mean * 1000, sd_mm, robust_mm);
    EXPECT_GT(mean, 0.15);
    EXPECT_LT(mean, 0.60);
    // Skin markers slide over the pelvis and thigh in a serve; the raw marker distances across
    // the same joints vary as much (SHO-ELB sd 20-23 mm), so this bounds model + artefact.
    EXPECT_LT(robust_mm, 12.0) << joint_name(a) << "-" << joint_name(b);
    EXPECT_LT(sd_mm, 15.0) << joint_name(a) << "-" << joint_name(b);
  }
}

// The serve's 39 markers streamed live as a bridge sends them (names with the first frame, gaps
// as occluded markers): mvalignd's joints are the file loader's, frame for frame.
TEST(RealC3d, TennisServeMarkersStreamedLiveGetTheFileJoints) {
  REQUIRE_DATA("mocap/c3d/kinematics_tennis_serve.c3d");
  Result<MarkerSequence> m = load_markers(path);
  ASSERT_TRUE(m) << m.status().message();
  Result<MocapSequence> file = plugin_gait_joints(*m);
  ASSERT_TRUE(file) << file.status().message();
  MarkerJoints live;
  int gaps = 0, joints_missing = 0;
  for (int f = 0; f < m->frame_count; ++f) {
    MocapFrame frame;
    frame.frame_number = f;
    frame.subject = "Derrick";
    frame.occluded.fill(true);
    for (int i = 0; i < m->marker_count(); ++i) {
      const bool lost = m->valid[m->at(f, i)] == 0;
      gaps += lost;
      frame.markers.push_back({m->position_m[m->at(f, i)].cast<float>(), m->residual_m[m->at(f, i)], lost});
    }
    if (f % 50 == 0) frame.marker_names = m->names;  // once a second at 50 Hz
    std::optional<MocapFrame> got = live.joints_for(frame, "bridge-qtm");
    ASSERT_TRUE(got) << "frame " << f;
    for (int k = 0; k < kJointCount; ++k) {
      const Joint j = joint_at(k);
      ASSERT_EQ(got->occluded[k], !file->has(f, j)) << joint_name(j) << " frame " << f;
      joints_missing += got->occluded[k];
      // float markers in, float joints out: to a few micrometres of the file's double path
      if (!got->occluded[k]) {
        EXPECT_LT((got->joint_in_world_m[k].cast<double>() - file->pos(f, j)).norm(), 2e-5) << joint_name(j);
      }
    }
  }
  std::printf("  tennis serve live: %d frames, %d marker gaps, %d joints missing as in the file\n", m->frame_count, gaps, joints_missing);
  EXPECT_EQ(live.frames_filled(), m->frame_count);
}

TEST(RealBvh, EveryBandaiAndCmuFileYieldsTheJointSet) {
  REQUIRE_DATA("mocap/bvh");
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(path)) {
    if (e.path().extension() != ".bvh") continue;
    SCOPED_TRACE(e.path().filename().string());
    Result<MocapSequence> s = load_mocap(e.path());
    ASSERT_TRUE(s) << s.status().message();
    ASSERT_GT(s->frame_count, 10);
    for (int j = 0; j < kJointCount; ++j) EXPECT_TRUE(s->has(0, joint_at(j)));
    // A human once units are guessed: head centre this high above the lower ankle when upright.
    double height = 0;
    for (int f = 0; f < s->frame_count; ++f)
      height = std::max(height, s->pos(f, Joint::kHead).z() - std::min(s->pos(f, Joint::kLAnkle).z(), s->pos(f, Joint::kRAnkle).z()));
    EXPECT_GT(height, 1.0);
    EXPECT_LT(height, 2.0);
    ++files;
  }
  EXPECT_GE(files, 100);
}

TEST(RealOpenPose, AllJsonLoadsAsBody25B) {
  REQUIRE_DATA("video/pose2sim_single/openpose_body25b");
  for (int cam = 1; cam <= 4; ++cam) {
    const fs::path dir = path / ("cam0" + std::to_string(cam));
    Result<KeypointSequence> k = load_keypoints(dir);
    ASSERT_TRUE(k) << k.status().message();
    EXPECT_EQ(k->frame_count(), 100);
    EXPECT_EQ(k->layout, "body25b") << "detected from the geometry of the points";
    int detected = 0;
    for (int r = 0; r < k->frame_count(); ++r) detected += k->has(r, Joint::kRHip);
    EXPECT_GT(detected, 90);
  }
}

// Joints triangulated from cameras 1-3 of the Pose2Sim clip, projected into camera 4 through its
// Qualisys calibration, land near camera 4's own OpenPose detections.
TEST(RealQualisys, TriangulatedJointsReprojectOntoTheFourthCamera) {
  REQUIRE_DATA("video/pose2sim_single");
  Result<CalibrationSet> calib = read_calibration(path / "Calib.qca.txt");
  ASSERT_TRUE(calib) << calib.status().message();
  ASSERT_EQ(calib->cameras.size(), 4u);
  EXPECT_EQ(calib->cameras[0].intrinsics.width_px, 1088);
  EXPECT_EQ(calib->cameras[0].intrinsics.height_px, 1920);
  std::vector<KeypointSequence> views;
  for (int cam = 1; cam <= 4; ++cam) {
    Result<KeypointSequence> k = load_keypoints(path / "openpose_body25b" / ("cam0" + std::to_string(cam)));
    ASSERT_TRUE(k) << k.status().message();
    views.push_back(std::move(*k));
  }
  std::vector<double> err_px;
  for (int r = 0; r < views[0].frame_count(); ++r) {
    for (int j = 0; j < kJointCount; ++j) {
      std::vector<Observation2> obs;
      for (int c = 0; c < 3; ++c) {
        const Keypoint2& kp = views[static_cast<std::size_t>(c)].keypoints[KeypointSequence::at(r, joint_at(j))];
        if (kp.confidence > 0.3f) obs.push_back({&calib->cameras[static_cast<std::size_t>(c)], {kp.x_px, kp.y_px}, kp.confidence});
      }
      const Keypoint2& target = views[3].keypoints[KeypointSequence::at(r, joint_at(j))];
      if (obs.size() < 2 || target.confidence <= 0.3f) continue;
      Eigen::Vector3d X;
      Eigen::Vector2d px;
      if (!triangulate_dlt(obs, &X) || !project(calib->cameras[3], X, &px)) continue;
      err_px.push_back((px - Eigen::Vector2d(target.x_px, target.y_px)).norm());
    }
  }
  ASSERT_GT(err_px.size(), 800u);
  std::nth_element(err_px.begin(), err_px.begin() + static_cast<long>(err_px.size() / 2), err_px.end());
  const double median = err_px[err_px.size() / 2];
  std::printf("  camera 4 reprojection: median %.1f px over %zu joints\n", median, err_px.size());
  RecordProperty("median_px", std::to_string(median));
  EXPECT_LT(median, 20.0);
}

// The hardware-synchronised clip is 1.7 s: too short for head height, fine for known timing.
// Mocap: joints triangulated from cameras 1-3; video: camera 4's OpenPose joints, aligned with
// frame i at mocap time i / 60 s and camera 4's intrinsics only (its pose unknown). The camera
// found is compared with the Qualisys calibration's, the projected joints with camera 4's
// detections.
TEST(RealQualisys, KnownTimingFindsTheFourthCameraOnAOneAndAHalfSecondClip) {
  REQUIRE_DATA("video/pose2sim_single");
  Result<CalibrationSet> calib = read_calibration(path / "Calib.qca.txt");
  ASSERT_TRUE(calib) << calib.status().message();
  std::vector<KeypointSequence> views;
  for (int cam = 1; cam <= 4; ++cam) {
    Result<KeypointSequence> k = load_keypoints(path / "openpose_body25b" / ("cam0" + std::to_string(cam)));
    ASSERT_TRUE(k) << k.status().message();
    views.push_back(std::move(*k));
  }
  Result<MocapSequence> mocap = triangulate_views({&views[0], &views[1], &views[2]}, {&calib->cameras[0], &calib->cameras[1], &calib->cameras[2]}, 60);
  ASSERT_TRUE(mocap) << mocap.status().message();
  std::vector<double> times;
  for (std::int64_t f : views[3].frame_index) times.push_back(static_cast<double>(f) / 60);
  AlignInput in;
  in.mocap = &*mocap;
  in.keypoints = &views[3];
  in.video_rate_hz = 60;
  in.intrinsics = calib->cameras[3].intrinsics;
  in.known_mocap_time_s = &times;
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  const CameraCalibration& truth = calib->cameras[3];
  const double rotation_deg = rec->camera.camera.cam_from_world.rotation.angularDistance(truth.cam_from_world.rotation) * 180 / M_PI;
  const double centre_m = (rec->camera.camera.centre_in_world() - truth.centre_in_world()).norm();
  std::vector<double> residual;
  for (const FrameAlignment& f : rec->frames)
    for (float r : f.residual_px)
      if (r >= 0) residual.push_back(r);
  ASSERT_GT(residual.size(), 1000u);
  std::nth_element(residual.begin(), residual.begin() + static_cast<long>(residual.size() / 2), residual.end());
  const double median_px = residual[residual.size() / 2];
  std::printf("  camera 4 from 100 frames with known timing: rotation %.2f deg and centre %.3f m from the Qualisys calibration; "
              "projected joints a median %.1f px from its OpenPose detections (%zu joints)\n", rotation_deg, centre_m, median_px, residual.size());
  RecordProperty("rotation_deg", std::to_string(rotation_deg));
  EXPECT_LT(rotation_deg, 3.0);
  EXPECT_LT(centre_m, 0.25);
  EXPECT_LT(median_px, 20.0);
  EXPECT_EQ(rec->frames.size(), 100u);
}

TEST(RealPanoptic, CalibrationHasEveryCamera) {
  REQUIRE_DATA("calib/panoptic_160906_band1/calibration_160906_band1.json");
  Result<CalibrationSet> all = read_calibration(path);
  ASSERT_TRUE(all) << all.status().message();
  EXPECT_EQ(all->cameras.size(), 520u);
  Result<std::string> text = read_file_bytes(path);
  ASSERT_TRUE(text);
  Result<CalibrationSet> hd = parse_panoptic_calibration(*text, path.string(), "hd");
  ASSERT_TRUE(hd);
  EXPECT_EQ(hd->cameras.size(), 31u);
  EXPECT_EQ(hd->cameras[0].intrinsics.width_px, 1920);
}

}  // namespace
}  // namespace mvalign
