// A camera watching a performance and a 2D joint detector looking at the frames. The detector
// model follows what paper Table 1 shows of CPM: every joint detected with its own spread and a
// bias (a detector marks the visible outline and the nose, not the joint centres a mocap system
// reports), a heavy tail, misses where a joint is hidden by the body (a visibility test against
// the body's capsules), left/right limb swaps in bursts that are likelier side-on, outliers on
// other body parts, and now and then a second, partial person.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "core/camera.hpp"
#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign::sim {

struct DetectorModel {
  std::array<double, kJointCount> spread_px{};  // sd per coordinate for a person `reference_height_px` tall
  std::array<Eigen::Vector3d, kJointCount> bias_m = zero_per_joint<Eigen::Vector3d>();  // (forward, outward, up) in the body's frame [m]
  double reference_height_px = 0;         // 0: spreads are in pixels whatever the person's size
  double heavy_tail_probability = 0;      // a detection with `heavy_tail_scale` times the spread
  double heavy_tail_scale = 3;
  double miss_probability = 0.03;         // of a visible joint
  double hidden_miss_probability = 0;     // of a joint the body hides from the camera
  double hidden_spread_scale = 2.5;       // hidden joints found anyway are found worse
  double swap_start_probability = 0;      // per frame and limb pair; x (1 + 4 x how side-on the body is)
  double swap_mean_frames = 8;
  double outlier_probability = 0.01;
  bool outliers_anywhere = true;          // true: a uniform random pixel; false: on another joint
  double ghost_start_probability = 0;     // per frame: a second, partial person appears for a burst
  double ghost_mean_frames = 15;
  float confidence = 0.8f, hidden_confidence = 0.4f, outlier_confidence = 0.4f;
  float confidence_jitter = 0;            // sd of the reported confidence around those values
  Status check() const;

  // Isotropic noise of `sd_px` on every joint, random misses and uniform outliers.
  static DetectorModel simple(double sd_px = 4.0, double miss = 0.03, double outlier = 0.01);
  // Modelled on the CPM column of paper Table 1 (1080p, a person about 550 px tall): detections
  // about 14 +- 24 px (median ~10 px) from the mocap joints, a few percent missed.
  static DetectorModel cpm_like();
};

// What one video frame shows: the performer's joints [m, world] and the camera of that frame.
struct FrameScene {
  std::array<Eigen::Vector3d, kJointCount> joint_in_world;
  CameraCalibration camera;
};

struct SecondPerson {
  int row;                                 // video frame row it appears in
  std::array<Keypoint2, kJointCount> keypoints;
};

struct Observation {
  KeypointSequence detected;               // the main person as the detector reports it
  KeypointSequence truth;                  // true projections (confidence 1; 0 behind the camera or outside the image)
  std::vector<std::uint8_t> hidden;        // [row * kJointCount + joint]: the body hides the joint
  std::vector<std::uint8_t> swapped;       // [row * 2 + limb]: arms (0) or legs (1) swapped left/right
  std::vector<SecondPerson> others;        // other people the detector reported
};

// One video frame per scene, numbered 0, 1, ...; `stature_m` sizes the body's capsules.
Observation observe_scenes(const std::vector<FrameScene>& scenes, double video_rate_hz, double stature_m,
                           const DetectorModel& model, std::uint32_t seed);

// A fixed camera on a mocap sequence: one video frame per entry of mocap_time_s [s on the mocap
// clock], the joints interpolated between mocap frames.
Observation observe(const MocapSequence& mocap, const CameraCalibration& camera, const std::vector<double>& mocap_time_s,
                    double video_rate_hz, const DetectorModel& model, std::uint32_t seed);

// Joints of `mocap` at time t [s on its clock], linearly interpolated; false if any is missing.
bool joints_at(const MocapSequence& mocap, double t_s, std::array<Eigen::Vector3d, kJointCount>* joints);

// A camera at `centre` looking at `target`, upright (world Z up is image up).
CameraCalibration look_at(const Intrinsics& intrinsics, const Eigen::Vector3d& centre, const Eigen::Vector3d& target);

}  // namespace mvalign::sim
