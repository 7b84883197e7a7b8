// Steps 3-5 of the offline method: the camera by MCMC on the current warp, then the warp by CTW
// under that camera, until the warp stops moving.
#include <algorithm>
#include <cmath>

#include "align/pipeline/offline_stages.hpp"

namespace mvalign {
namespace {

// Features: x, y of every joint. The mocap is sampled at the video rate so that the warp runs
// diagonally at rate 1 and the step penalty can hold it steady.
RowMatrixXd projected_mocap_rows(const AlignContext& c, const CameraCalibration& cam, int count, double mocap_per_video) {
  RowMatrixXd Y(count, 2 * kJointCount);
  const Eigen::Vector2d centre(cam.intrinsics.cx_px, cam.intrinsics.cy_px);
  for (int y = 0; y < count; ++y) {
    const Projected p = project_at(c.mocap, cam, y * mocap_per_video);
    for (int j = 0; j < kJointCount; ++j) Y.row(y).segment<2>(2 * j) = p.ok[static_cast<std::size_t>(j)] ? p.px[static_cast<std::size_t>(j)] : centre;
  }
  return Y;
}

// Video rows take the cleaned detections; joints without one take the projection at the current
// warp, so that they pull neither way.
RowMatrixXd detection_rows(const AlignContext& c, const CameraCalibration& cam, const Warp& warp) {
  const KeypointSequence& kp = c.keypoints();
  RowMatrixXd X(c.rows(), 2 * kJointCount);
  const Eigen::Vector2d centre(cam.intrinsics.cx_px, cam.intrinsics.cy_px);
  for (int r = 0; r < c.rows(); ++r) {
    const Projected p = project_at(c.mocap, cam, warp[static_cast<std::size_t>(r)]);
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& k = kp.keypoints[KeypointSequence::at(r, joint_at(j))];
      Eigen::Vector2d v = k.confidence > 0 ? Eigen::Vector2d(k.x_px, k.y_px) : p.px[static_cast<std::size_t>(j)];
      if (!std::isfinite(v.x()) || !std::isfinite(v.y())) v = centre;
      X.row(r).segment<2>(2 * j) = v;
    }
  }
  return X;
}

// The camera of round `round`: from the ring of starts (and a given pose) in the first, warm
// from the last camera after.
Result<CameraPoseEstimate> round_camera(const AlignContext& c, const Warp& warp, const Intrinsics& intrinsics,
                                        const std::optional<Rigid3>& pose, int round) {
  const std::vector<Correspondence> corr = camera_correspondences(c, warp);
  std::vector<Rigid3> starts;
  McmcCameraOptions co = c.camera;
  if (pose && round > 0) {
    starts.push_back(*pose);
    co = warm_start(c.camera, 2);
  } else {
    // A given pose may come from another world frame: it joins the search, it does not replace it.
    starts = camera_starts(corr, c.options->camera_starts, c.head_height_m);
    if (pose) starts.insert(starts.begin(), *pose);
  }
  co.seed = c.camera.seed + static_cast<std::uint32_t>(round);
  return estimate_camera_mcmc(corr, intrinsics, starts, co);
}

// The CTW warp of X against Y from `initial` (banded round it), smoothed [Y rows per video row],
// and its iterations.
Result<std::pair<std::vector<double>, int>> ctw_warp(const AlignContext& c, const WarpPath& initial, const RowMatrixXd& X,
                                                     const RowMatrixXd& Y, const CtwOptions& ctw_opts) {
  const OfflineAlignOptions& o = *c.options;
  Result<CtwResult> path = ctw(X, Y, ctw_opts, &initial);
  if (!path) return path.status().with_context("canonical time warping");
  return std::make_pair(smooth_warp(warp_centre(path->path, c.rows()), static_cast<int>(std::lround(o.warp_smoothing_s * c.video_rate_hz)),
                                    o.warp_cliff_s * c.video_rate_hz),
                        path->iterations);
}

// A warp's fit under a camera: the clamped distance after each frame's median offset, as the
// output will show it, over every third video frame [px per joint].
double warp_fit(const AlignContext& c, const CameraCalibration& cam, const Warp& warp) {
  double sum = 0;
  long joints = 0;
  for (int r = 0; r < c.rows(); r += 3) {
    const double f = warp[static_cast<std::size_t>(r)];
    if (f < 0 || f > c.mocap.frame_count - 1) continue;
    const FrameFit fit = frame_fit(c.detections(r), project_at(c.mocap, cam, f), c.camera.clamp_px);
    sum += fit.cost_px;
    joints += fit.joints >= 3 ? fit.joints : 0;
  }
  return joints > 0 ? sum / static_cast<double>(joints) : c.camera.clamp_px;
}

}  // namespace

Result<WarpRound> warp_round(const AlignContext& c, const CameraCalibration& cam, const Warp& warp) {
  const OfflineAlignOptions& o = *c.options;
  const int rows = c.rows();
  const double mocap_per_video = c.mocap.rate_hz / c.video_rate_hz;  // mocap frames per Y row
  const int ycount = std::max(2, static_cast<int>(std::floor((c.mocap.frame_count - 1) / mocap_per_video)) + 1);
  const RowMatrixXd Y = projected_mocap_rows(c, cam, ycount, mocap_per_video), X = detection_rows(c, cam, warp);
  std::vector<double> warp_y(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) warp_y[static_cast<std::size_t>(r)] = warp[static_cast<std::size_t>(r)] / mocap_per_video;
  const WarpPath initial = path_from_warp(warp_y, ycount);
  CtwOptions ctw_opts = o.ctw;
  ctw_opts.band_radius = std::max(2, static_cast<int>(o.band_s * c.video_rate_hz));
  auto next = ctw_warp(c, initial, X, Y, ctw_opts);
  if (!next) return next.status();
  const auto to_mocap = [&](const std::vector<double>& y) {
    Warp w(static_cast<std::size_t>(rows));
    for (int r = 0; r < rows; ++r) w[static_cast<std::size_t>(r)] = y[static_cast<std::size_t>(r)] * mocap_per_video;
    return w;
  };
  WarpRound out;
  out.warp = to_mocap(next->first);
  out.ctw_iterations = next->second;
  // CCA fitted along a wrong first warp can hold the warp there (the canonical directions it
  // learns favour the pairing they were learnt on): a more regularised CCA is tried too, and its
  // warp kept where it fits clearly better under the camera. Where the two warps agree (within a
  // video frame on average) the fits would too: no fit to compare.
  if (o.ctw_alternative_regularisation > 0 && o.ctw_alternative_regularisation != ctw_opts.cca.regularisation) {
    ctw_opts.cca.regularisation = o.ctw_alternative_regularisation;
    if (auto alt = ctw_warp(c, initial, X, Y, ctw_opts)) {
      Warp alt_warp = to_mocap(alt->first);
      double apart = 0;
      for (int r = 0; r < rows; ++r) apart += std::abs(alt_warp[static_cast<std::size_t>(r)] - out.warp[static_cast<std::size_t>(r)]);
      if (apart / rows > mocap_per_video && warp_fit(c, cam, alt_warp) < o.ctw_alternative_ratio * warp_fit(c, cam, out.warp)) {
        out.warp = std::move(alt_warp);
        out.ctw_iterations = alt->second;
      }
    }
  }
  double change = 0;
  for (int r = 0; r < rows; ++r) change += std::abs(out.warp[static_cast<std::size_t>(r)] - warp[static_cast<std::size_t>(r)]);
  out.change_frames = change / rows / mocap_per_video;
  return out;
}

Result<Rounds> run_rounds(const AlignContext& c, Warp warp, std::optional<Rigid3> pose) {
  const OfflineAlignOptions& o = *c.options;
  Rounds out;
  Intrinsics intrinsics = c.intrinsics;
  for (int it = 0; it < o.max_iterations; ++it) {
    c.progress("round " + std::to_string(it + 1) + ": camera pose", 0.1 + 0.8 * it / o.max_iterations);
    IterationLog log;
    Result<CameraPoseEstimate> est = round_camera(c, warp, intrinsics, pose, it);
    if (!est) return est.status().with_context("camera pose");
    out.camera = *est;
    intrinsics = est->camera.intrinsics;
    pose = est->camera.cam_from_world;
    log.camera_distance_px = est->mean_distance_px;
    if (c.known_warp) {  // the camera on the known warp is all there is to fit
      out.converged = true;
      out.history.push_back(log);
      break;
    }
    c.progress("round " + std::to_string(it + 1) + ": time warp", 0.1 + 0.8 * (it + 0.5) / o.max_iterations);
    Result<WarpRound> round = warp_round(c, est->camera, warp);
    if (!round) return round.status();
    warp = std::move(round->warp);
    log.ctw_iterations = round->ctw_iterations;
    log.warp_change_frames = round->change_frames;
    out.history.push_back(log);
    if (log.warp_change_frames < o.converged_warp_frames) {
      out.converged = true;
      break;
    }
  }
  Result<CameraPoseEstimate> est = estimate_camera_mcmc(camera_correspondences(c, warp), intrinsics, {*pose}, warm_start(c.camera, 1));
  if (est && est->mean_distance_px <= out.camera.mean_distance_px) out.camera = *est;
  out.score = start_score(c, warp, out.camera.mean_distance_px);
  out.warp = std::move(warp);
  return out;
}

}  // namespace mvalign
