// A synthetic scene for the offline method's tests: a procedural performer captured at 100 Hz
// and filmed at 30 fps through a known camera, with the true warp and true 2D joints.
#pragma once

#include <algorithm>
#include <cmath>

#include "align/pipeline/offline_aligner.hpp"
#include "sim/camera/observe.hpp"
#include "sim/performer/procedural_performer.hpp"

namespace mvalign::test {

inline CameraCalibration scene_camera() {
  return sim::look_at({1280, 720, 1000, 1000, 640, 360, {-0.05, 0.01, 0, 0, 0}}, {1.5, -5.0, 1.3}, {0, 0, 0.9});
}

struct Scene {
  MocapSequence mocap;
  KeypointSequence detections, truth;
  std::vector<double> true_mocap_time;  // per video frame
  CameraCalibration camera;
};

// Simultaneous pairing (the video shows the captured performance) through a known camera, at
// 30 fps, 6 s into the mocap (video_s of video), optionally with a slow nonlinear warp (another take); detections
// with 4 px noise, 5% misses and 2% outliers.
inline Scene make_scene(double warp_amplitude_s, std::uint32_t seed, double video_s = 50) {
  Scene s;
  sim::PerformerOptions po;
  po.duration_s = 70;
  po.seed = seed;
  s.mocap = *sim::synthesize_performance(po);
  s.camera = scene_camera();
  for (int v = 0; v < static_cast<int>(video_s * 30); ++v) {
    const double tv = v / 30.0;
    s.true_mocap_time.push_back(tv + 6.0 + warp_amplitude_s * std::sin(2 * M_PI * tv / 23.0));
  }
  const sim::DetectorModel noise = sim::DetectorModel::simple(4.0, 0.05, 0.02);
  sim::Observation o = sim::observe(s.mocap, s.camera, s.true_mocap_time, 30.0, noise, seed + 100);
  s.detections = std::move(o.detected);
  s.truth = std::move(o.truth);
  return s;
}

struct Errors { double temporal_median_ms, temporal_p95_ms, spatial_mean_px, spatial_median_px; };

inline Errors evaluate(const Scene& s, const AlignmentRecord& rec) {
  std::vector<double> dt, dx;
  for (std::size_t r = 0; r < rec.frames.size(); ++r) {
    dt.push_back(std::abs(rec.frames[r].mocap_time_s - s.true_mocap_time[r]) * 1e3);
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& t = s.truth.keypoints[KeypointSequence::at(static_cast<int>(r), joint_at(j))];
      if (t.confidence <= 0 || !rec.frames[r].projected_px[static_cast<std::size_t>(j)].allFinite()) continue;
      dx.push_back((rec.frames[r].projected_px[static_cast<std::size_t>(j)] - Eigen::Vector2d(t.x_px, t.y_px)).norm());
    }
  }
  auto pct = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * (v.size() - 1))];
  };
  double mean = 0;
  for (double d : dx) mean += d;
  return {pct(dt, 0.5), pct(dt, 0.95), mean / static_cast<double>(dx.size()), pct(dx, 0.5)};
}

}  // namespace mvalign::test
