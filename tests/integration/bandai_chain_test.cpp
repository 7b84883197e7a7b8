// Real mocap, inter-performer: a routine chained from Bandai clips in one style is the reference;
// the same routine in another style, projected through camera 1 of the Pose2Sim Qualisys
// calibration with detector noise, is the video. Truth is known at every clip boundary (the same
// movement starts in both) and for every 2D joint of the video performer.
#include <gtest/gtest.h>

#include "integration/real_data.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "align/pipeline/offline_aligner.hpp"
#include "formats/bvh.hpp"
#include "formats/calibration.hpp"
#include "sim/camera/observe.hpp"

namespace mvalign {
namespace {

namespace fs = std::filesystem;

using testing::data_dir;

// The movements done in place, once each (the walks leave the small lab's field of view; a
// repeated movement would make the routine ambiguous to any aligner).
const char* const kRoutine[] = {"bow", "bye", "guide", "byebye"};

// Clips end to end; each clip is moved on the floor so that its pelvis starts where the last one
// ended (no blending: the joins are a few frames of fast motion at most).
struct Chain {
  MocapSequence mocap;
  std::vector<double> clip_start_s;
};

Result<Chain> chain(const fs::path& dir, const std::string& style) {
  Chain c;
  c.mocap.rate_hz = 0;
  Eigen::Vector3d end_pelvis = Eigen::Vector3d::Zero();
  for (const char* motion : kRoutine) {
    Result<MocapSequence> clip = read_bvh(dir / ("dataset-1_" + std::string(motion) + "_" + style + "_001.bvh"));
    if (!clip) return clip.status();
    if (c.mocap.rate_hz == 0) c.mocap.rate_hz = clip->rate_hz;
    auto pelvis = [&](int f) { return Eigen::Vector3d(0.5 * (clip->pos(f, Joint::kLHip) + clip->pos(f, Joint::kRHip))); };
    Eigen::Vector3d shift = end_pelvis - pelvis(0);
    shift.z() = 0;
    if (c.mocap.frame_count == 0) shift.setZero();
    c.clip_start_s.push_back(c.mocap.frame_count / c.mocap.rate_hz);
    const int base = c.mocap.frame_count;
    MocapSequence grown = c.mocap;
    grown.resize(base + clip->frame_count);
    std::copy(c.mocap.joint_in_world_m.begin(), c.mocap.joint_in_world_m.end(), grown.joint_in_world_m.begin());
    std::copy(c.mocap.valid.begin(), c.mocap.valid.end(), grown.valid.begin());
    for (int f = 0; f < clip->frame_count; ++f)
      for (int j = 0; j < kJointCount; ++j) {
        grown.joint_in_world_m[MocapSequence::at(base + f, joint_at(j))] = clip->pos(f, joint_at(j)) + shift;
        grown.valid[MocapSequence::at(base + f, joint_at(j))] = clip->has(f, joint_at(j));
      }
    end_pelvis = pelvis(clip->frame_count - 1) + shift;
    c.mocap = std::move(grown);
  }
  return c;
}

// The point the calibrated cameras look at: least-squares meeting point of their optical axes.
Eigen::Vector3d convergence_point(const CalibrationSet& set) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const CameraCalibration& c : set.cameras) {
    const Eigen::Vector3d o = c.centre_in_world();
    const Eigen::Vector3d d = c.cam_from_world.rotation.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * o;
  }
  return A.ldlt().solve(b);
}

TEST(RealBandai, InterStyleRoutineThroughAQualisysCamera) {
  const fs::path bandai = data_dir() / "mocap/bvh/bandai", calib = data_dir() / "video/pose2sim_single/Calib.qca.txt";
  if (!fs::exists(bandai) || !fs::exists(calib)) GTEST_SKIP() << "real data not found under " << data_dir();
  const std::string style = "proud";  // the video performer's manner; the reference is "normal"
  Result<Chain> reference = chain(bandai, "normal"), performer = chain(bandai, style);
  ASSERT_TRUE(reference) << reference.status().message();
  ASSERT_TRUE(performer) << performer.status().message();
  Result<CalibrationSet> set = read_calibration(calib);
  ASSERT_TRUE(set) << set.status().message();
  const CameraCalibration& cam = set->cameras[0];
  // Stand the video performer where the lab's cameras look, feet on the floor (z = 0).
  const Eigen::Vector3d target = convergence_point(*set);
  MocapSequence video_body = performer->mocap;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double floor = 1e9;
  for (int f = 0; f < video_body.frame_count; ++f) {
    mean += 0.5 * (video_body.pos(f, Joint::kLHip) + video_body.pos(f, Joint::kRHip));
    floor = std::min({floor, video_body.pos(f, Joint::kLAnkle).z(), video_body.pos(f, Joint::kRAnkle).z()});
  }
  mean /= video_body.frame_count;
  const Eigen::Vector3d shift(target.x() - mean.x(), target.y() - mean.y(), -floor + 0.08);
  for (auto& p : video_body.joint_in_world_m) p += shift;
  std::vector<double> times;
  for (int v = 0; v < static_cast<int>(video_body.duration_s() * 30.0) - 1; ++v) times.push_back(v / 30.0);
  const sim::Observation seen = sim::observe(video_body, cam, times, 30.0, sim::DetectorModel::simple(), 5);

  AlignInput in{&reference->mocap, &seen.detected, 30.0, cam.intrinsics, std::nullopt};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  // Spatial: the aligned reference joints against the video performer's true 2D joints.
  std::vector<double> dx, raw;
  for (std::size_t r = 0; r < rec->frames.size(); ++r)
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& t = seen.truth.keypoints[KeypointSequence::at(static_cast<int>(r), joint_at(j))];
      const Keypoint2& d = seen.detected.keypoints[KeypointSequence::at(static_cast<int>(r), joint_at(j))];
      if (t.confidence <= 0) continue;
      dx.push_back((rec->frames[r].projected_px[static_cast<std::size_t>(j)] - Eigen::Vector2d(t.x_px, t.y_px)).norm());
      if (d.confidence > 0) raw.push_back(std::hypot(d.x_px - t.x_px, d.y_px - t.y_px));
    }
  auto mean_of = [](const std::vector<double>& v) { double s = 0; for (double x : v) s += x; return s / static_cast<double>(v.size()); };
  std::vector<double> sorted = dx;
  std::sort(sorted.begin(), sorted.end());
  // Temporal: at each clip start of the video, the warp should point at the same clip start of
  // the reference.
  std::vector<double> boundary_ms;
  for (std::size_t k = 1; k < performer->clip_start_s.size(); ++k) {
    const auto row = static_cast<std::size_t>(std::lround(performer->clip_start_s[k] * 30.0));
    if (row >= rec->frames.size()) break;
    boundary_ms.push_back(std::abs(rec->frames[row].mocap_time_s - reference->clip_start_s[k]) * 1e3);
  }
  std::sort(boundary_ms.begin(), boundary_ms.end());
  std::printf("  Bandai normal -> %s via Qualisys cam01: %d reference frames, %zu video frames; spatial mean %.1f px (median %.1f),"
              " raw detections %.1f px; clip-boundary error median %.0f ms, max %.0f ms; %zu rounds; warnings %zu\n",
              style.c_str(), reference->mocap.frame_count, rec->frames.size(), mean_of(dx), sorted[sorted.size() / 2], mean_of(raw),
              boundary_ms[boundary_ms.size() / 2], boundary_ms.back(), rec->history.size(), rec->warnings.size());
  std::printf("  started from: %s\n", rec->start.c_str());
  // Measured when written (normal -> proud): spatial mean 50 px on a 1088 x 1920 image where
  // the performer is about 1500 px tall, clip boundaries 0.57 s median, 1.8 s at worst. Another
  // performer's poses differ from the reference's, so the spatial error has a floor well above
  // the detector noise; the bounds keep what works from regressing.
  EXPECT_LT(mean_of(dx), 70.0);
  EXPECT_LT(boundary_ms[boundary_ms.size() / 2], 1000.0);
}

}  // namespace
}  // namespace mvalign
