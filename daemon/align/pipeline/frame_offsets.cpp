// Step 6 of the offline method: a per-frame offset (and optional scale) of the projected mocap
// onto the detections, with the camera refitted under those offsets where that fits clearly
// better; and the per-frame output the alignment hands back.
#include <algorithm>
#include <cmath>

#include "align/pipeline/offline_stages.hpp"

namespace mvalign {

FramePairing pair_frames(const AlignContext& c, const CameraCalibration& camera, const Warp& warp) {
  FramePairing out;
  const auto rows = static_cast<std::size_t>(c.rows());
  out.projected.resize(rows);
  out.pairs.resize(rows);
  for (std::size_t r = 0; r < rows; ++r) {
    // A row the warp puts outside the mocap (a line warp, or known timing) has no projection.
    if (warp[r] >= 0 && warp[r] <= c.mocap.frame_count - 1) out.projected[r] = project_at(c.mocap, camera, warp[r]);
    const FrameDetections d = c.detections(static_cast<int>(r));
    for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k) {
      out.pairs[r].projected_px[k] = out.projected[r].px[k];
      out.pairs[r].detected_px[k] = d.px[k];
      out.pairs[r].usable[k] = out.projected[r].ok[k] && d.usable[k];
    }
  }
  out.corrections = fit_frame_corrections(out.pairs, c.options->frame_offset);
  return out;
}

void row_distances(const FramePairing& p, double clamp_px, std::vector<double>* sum, std::vector<int>* count) {
  sum->assign(p.pairs.size(), 0.0);
  count->assign(p.pairs.size(), 0);
  for (std::size_t r = 0; r < p.pairs.size(); ++r)
    for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k)
      if (p.pairs[r].usable[k]) {
        (*sum)[r] += std::min((p.pairs[r].detected_px[k] - p.corrections[r].apply(p.pairs[r].projected_px[k])).norm(), clamp_px);
        ++(*count)[r];
      }
}

double corrected_distance(const FramePairing& p, double clamp_px) {
  std::vector<double> sums;
  std::vector<int> counts;
  row_distances(p, clamp_px, &sums, &counts);
  double sum = 0;
  long n = 0;
  for (std::size_t r = 0; r < sums.size(); ++r) sum += sums[r], n += counts[r];
  return n ? sum / static_cast<double>(n) : 0.0;
}

CameraPoseEstimate refit_under_offsets(const AlignContext& c, const Warp& warp, CameraPoseEstimate camera) {
  FramePairing pairing = pair_frames(c, camera.camera, warp);
  double best = corrected_distance(pairing, c.camera.clamp_px);
  const Intrinsics intrinsics = camera.camera.intrinsics;
  for (int round = 0; round < c.options->offset_camera_rounds; ++round) {
    Result<CameraPoseEstimate> est = estimate_camera_mcmc(camera_correspondences(c, warp, &pairing.corrections), intrinsics,
                                                          {camera.camera.cam_from_world}, warm_start(c.camera, 1));
    if (!est) break;
    FramePairing next = pair_frames(c, est->camera, warp);
    const double distance = corrected_distance(next, c.camera.clamp_px);
    // The first refit must gain clearly (not just fit the detector's bias); later ones keep going.
    if (distance >= (round == 0 ? 0.98 : 0.995) * best) break;
    best = distance;
    camera = *est;
    pairing = std::move(next);
  }
  return camera;
}

std::vector<FrameAlignment> assemble_frames(const AlignContext& c, const Warp& warp, const FramePairing& pairing) {
  const KeypointSequence& kp = c.keypoints();
  std::vector<FrameAlignment> frames(static_cast<std::size_t>(c.rows()));
  for (std::size_t r = 0; r < frames.size(); ++r) {
    FrameAlignment& fa = frames[r];
    const FrameCorrection& correction = pairing.corrections[r];
    fa.video_frame = kp.frame_index[r];
    fa.mocap_time_s = c.mocap.start_time_s + warp[r] / c.mocap.rate_hz;
    fa.offset_px = correction.offset_px;
    fa.scale = correction.scale;
    const Projected& p = pairing.projected[r];
    for (int j = 0; j < kJointCount; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const std::size_t idx = KeypointSequence::at(static_cast<int>(r), joint_at(j));
      const Keypoint2& d = kp.keypoints[idx];
      fa.projected_px[k] = p.ok[k] ? correction.apply(p.px[k]) : Eigen::Vector2d(std::nan(""), std::nan(""));
      fa.flags[k] = c.cleaned.flags[idx];
      fa.confidence[k] = d.confidence;
      fa.residual_px[k] = (p.ok[k] && d.confidence > 0) ? static_cast<float>((Eigen::Vector2d(d.x_px, d.y_px) - fa.projected_px[k]).norm()) : -1.0f;
    }
  }
  return frames;
}

}  // namespace mvalign
