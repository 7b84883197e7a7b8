#include "align/pipeline/offline_aligner.hpp"

#include <algorithm>
#include <cmath>

#include "align/pipeline/warp_tools.hpp"
#include "align/spatial/frame_offset.hpp"

namespace mvalign {
namespace {

// A camera-free first warp: CTW between body-centred mocap joints (3D, pelvis at the origin) and
// torso-normalised detected joints (2D, neck at the origin) at `rate_hz`, where CCA relates the
// two modalities. Unlike the head-height map it follows a different tempo (another performer).
// Returns the mocap frame of every keypoint row, or nothing when the data do not allow it.
std::optional<std::vector<double>> coarse_warp(const MocapSequence& mocap, const KeypointSequence& kp, double video_rate_hz,
                                               double rate_hz, const CtwOptions& base) {
  const int stride = std::max(1, static_cast<int>(std::lround(video_rate_hz / rate_hz)));
  const int rows = kp.frame_count();
  std::vector<int> sample_rows;
  for (int r = 0; r < rows; r += stride) sample_rows.push_back(r);
  const int nm = static_cast<int>(mocap.duration_s() * rate_hz);
  if (sample_rows.size() < 10 || nm < 10) return std::nullopt;
  RowMatrixXd X(static_cast<Eigen::Index>(sample_rows.size()), 2 * kJointCount), Y(nm, 3 * kJointCount);
  X.setZero();
  Y.setZero();
  for (std::size_t i = 0; i < sample_rows.size(); ++i) {
    const int r = sample_rows[i];
    auto at = [&](Joint j) { const Keypoint2& k = kp.keypoints[KeypointSequence::at(r, j)]; return Eigen::Vector2d(k.x_px, k.y_px); };
    if (!kp.has(r, Joint::kNeck) || !kp.has(r, Joint::kLHip) || !kp.has(r, Joint::kRHip)) continue;
    const Eigen::Vector2d neck = at(Joint::kNeck);
    const double torso = (neck - 0.5 * (at(Joint::kLHip) + at(Joint::kRHip))).norm();
    if (!(torso > 1)) continue;
    for (int j = 0; j < kJointCount; ++j)
      if (kp.has(r, joint_at(j))) X.row(static_cast<Eigen::Index>(i)).segment<2>(2 * j) = (at(joint_at(j)) - neck) / torso;
  }
  for (int k = 0; k < nm; ++k) {
    std::array<Eigen::Vector3d, kJointCount> joints;
    std::array<bool, kJointCount> valid;
    mocap_joints_at(mocap, k * mocap.rate_hz / rate_hz, &joints, &valid);
    if (!valid[static_cast<std::size_t>(index(Joint::kLHip))] || !valid[static_cast<std::size_t>(index(Joint::kRHip))]) continue;
    const Eigen::Vector3d pelvis = 0.5 * (joints[static_cast<std::size_t>(index(Joint::kLHip))] + joints[static_cast<std::size_t>(index(Joint::kRHip))]);
    for (int j = 0; j < kJointCount; ++j)
      if (valid[static_cast<std::size_t>(j)]) Y.row(k).segment<3>(3 * j) = joints[static_cast<std::size_t>(j)] - pelvis;
  }
  CtwOptions o = base;
  o.band_radius = 0;  // the whole plane: nothing is known yet
  Result<CtwResult> w = ctw(X, Y, o);
  if (!w) return std::nullopt;
  const std::vector<double> centre = warp_centre(w->path, static_cast<int>(sample_rows.size()));
  std::vector<double> out(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) {
    const double pos = static_cast<double>(r) / stride;
    const auto a = std::min(static_cast<std::size_t>(pos), centre.size() - 1);
    const auto b = std::min(a + 1, centre.size() - 1);
    const double f = std::clamp(pos - static_cast<double>(a), 0.0, 1.0);
    out[static_cast<std::size_t>(r)] = ((1 - f) * centre[a] + f * centre[b]) * mocap.rate_hz / rate_hz;
  }
  return out;
}

}  // namespace

Status OfflineAlignOptions::check() const {
  MVALIGN_RETURN_IF_ERROR(clean.check());
  MVALIGN_RETURN_IF_ERROR(temporal.check());
  MVALIGN_RETURN_IF_ERROR(camera.check());
  MVALIGN_RETURN_IF_ERROR(ctw.check());
  MVALIGN_RETURN_IF_ERROR(frame_offset.check());
  if (max_iterations < 1) return invalid_argument("max_iterations must be >= 1");
  if (offset_camera_rounds < 0) return invalid_argument("offset_camera_rounds must be >= 0");
  if (!(refine_window_s >= 0 && refine_shift_frames >= 0 && refine_shift_frames <= 10))
    return invalid_argument("refine_window_s must be >= 0 and refine_shift_frames in [0, 10]");
  if (camera_frames < 2) return invalid_argument("camera_frames must be >= 2");
  if (!(band_s > 0)) return invalid_argument("band_s must be > 0");
  return Status::ok();
}

Result<AlignmentRecord> align_offline(const AlignInput& in, const OfflineAlignOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  if (!in.mocap || !in.keypoints) return invalid_argument("align needs both mocap and keypoints");
  const MocapSequence& raw_mocap = *in.mocap;
  const KeypointSequence& raw_kp = *in.keypoints;
  if (!(in.video_rate_hz > 0)) return invalid_argument("the video frame rate is unknown: give it (OpenPose JSON does not carry it)");
  if (!(raw_mocap.rate_hz > 0) || raw_mocap.frame_count < 10) return Status(ErrorCode::kFailedPrecondition, "the mocap sequence is too short");
  if (raw_kp.frame_count() < 10) return Status(ErrorCode::kFailedPrecondition, "the keypoint sequence has fewer than 10 frames");
  {
    // Head height is measured against the torso and the camera needs spread-out points: the
    // shoulders, hips and head must be seen in a good share of the frames.
    std::string missing;
    for (Joint j : {Joint::kHead, Joint::kLShoulder, Joint::kRShoulder, Joint::kLHip, Joint::kRHip}) {
      int seen = 0;
      for (int f = 0; f < raw_kp.frame_count(); ++f) seen += raw_kp.keypoints[KeypointSequence::at(f, j)].confidence > 0;
      if (seen < raw_kp.frame_count() / 4) missing += (missing.empty() ? "" : ", ") + std::string(joint_name(j));
    }
    if (!missing.empty())
      return Status(ErrorCode::kFailedPrecondition, "too few joints in the keypoints: " + missing +
                                                        " detected in under a quarter of the frames (head, shoulders and hips are needed)");
  }
  if (in.intrinsics.width_px <= 0 || in.intrinsics.height_px <= 0)
    return invalid_argument("the image size is unknown: give a camera file or the keypoints' image size");
  for (Joint j : {Joint::kNeck, Joint::kHead}) {
    int have = 0;
    for (int f = 0; f < raw_mocap.frame_count; ++f) have += raw_mocap.has(f, j);
    if (have < raw_mocap.frame_count / 2)
      return Status(ErrorCode::kFailedPrecondition, "the mocap has no " + std::string(joint_name(j)) + " in most frames: head height cannot be measured");
  }

  auto progress = [&](const std::string& stage, double done) {
    if (o.progress) o.progress(stage, done);
  };
  progress("cleaning", 0.0);
  AlignmentRecord rec;
  const MocapSequence mocap = fill_mocap_gaps(raw_mocap, static_cast<int>(o.mocap_max_gap_s * raw_mocap.rate_hz));
  Result<CleanedKeypoints> cleaned = clean_keypoints(raw_kp, o.clean);
  if (!cleaned) return cleaned.status();
  rec.cleaned = std::move(*cleaned);
  const KeypointSequence& kp = rec.cleaned.keypoints;
  const int rows = kp.frame_count();
  auto video_time = [&](int r) { return static_cast<double>(kp.frame_index[static_cast<std::size_t>(r)]) / in.video_rate_hz; };
  auto usable = [&](int r, Joint j) {
    const std::size_t k = KeypointSequence::at(r, j);
    return kp.keypoints[k].confidence >= o.min_detection_confidence && (rec.cleaned.flags[k] & kMeasured);
  };

  // 2. Global temporal alignment.
  progress("global temporal alignment", 0.05);
  const SampledSignal hm = mocap_head_height(mocap);
  const SampledSignal hv = video_head_height(kp, in.video_rate_hz);
  Result<LinearTimeMap> global = estimate_global_offset(hm, hv, o.temporal);
  if (!global) return global.status().with_context("global temporal alignment");
  rec.global = *global;
  if (rec.global.confidence < o.min_temporal_confidence)
    rec.warnings.push_back("global temporal alignment is ambiguous (confidence " + std::to_string(rec.global.confidence) + ")");
  std::vector<double> warp_frame(static_cast<std::size_t>(rows));  // mocap frame per keypoint row
  auto set_linear_warp = [&](double scale, double offset_s) {
    for (int r = 0; r < rows; ++r)
      warp_frame[static_cast<std::size_t>(r)] = (scale * video_time(r) + offset_s - mocap.start_time_s) * mocap.rate_hz;
  };
  set_linear_warp(rec.global.scale, rec.global.offset_s);

  Intrinsics intr = in.intrinsics;
  McmcCameraOptions cam_opts = o.camera;
  if (!(intr.fx_px > 0)) {
    // Unknown camera: start from a normal lens (horizontal field of view about 55 degrees).
    intr.fx_px = intr.fy_px = 0.96 * std::max(intr.width_px, intr.height_px);
    intr.cx_px = intr.width_px / 2.0;
    intr.cy_px = intr.height_px / 2.0;
    cam_opts.estimate_focal = true;
    rec.warnings.push_back("focal length estimated (no camera intrinsics given)");
  }

  // Camera correspondences on frames spread over the video; with `shift`, each detection moves
  // by minus its frame's offset (the camera under per-frame offsets).
  auto correspondences = [&](const std::vector<FrameCorrection>* shift = nullptr) {
    std::vector<Correspondence> corr;
    const int step = std::max(1, rows / o.camera_frames);
    for (int r = 0; r < rows; r += step) {
      const double wf = warp_frame[static_cast<std::size_t>(r)];
      if (wf < 0 || wf > mocap.frame_count - 1) continue;  // no mocap at that time
      std::array<Eigen::Vector3d, kJointCount> joints;
      std::array<bool, kJointCount> valid;
      mocap_joints_at(mocap, wf, &joints, &valid);
      for (int j = 0; j < kJointCount; ++j) {
        if (!valid[static_cast<std::size_t>(j)] || !usable(r, joint_at(j))) continue;
        const Keypoint2& k = kp.keypoints[KeypointSequence::at(r, joint_at(j))];
        Eigen::Vector2d px(k.x_px, k.y_px);
        if (shift) px -= (*shift)[static_cast<std::size_t>(r)].offset_px;
        corr.push_back({joints[static_cast<std::size_t>(j)], px, 1.0});
      }
    }
    return corr;
  };
  double head_height = 0;
  for (int f = 0; f < mocap.frame_count; ++f) head_height += mocap.has(f, Joint::kHead) ? mocap.pos(f, Joint::kHead).z() : 0;
  head_height /= mocap.frame_count;

  auto frames_outside = [&]() {
    int n = 0;
    for (double w : warp_frame) n += w < 0 || w > mocap.frame_count - 1;
    return n;
  };
  std::optional<Rigid3> chosen_pose;  // the camera that decided between candidate starts
  {
    // Candidate first warps: the head-height map, its next-best peaks when it is ambiguous, and
    // the camera-free coarse CTW warp (which follows another performer's tempo). The camera fit
    // of a short search decides between them.
    std::vector<std::pair<std::string, std::vector<double>>> candidates;
    candidates.emplace_back("head-height offset " + std::to_string(rec.global.offset_s) + " s", warp_frame);
    if (rec.global.confidence < o.ambiguous_confidence)
      for (const auto& alternative : rec.global.alternatives) {
        set_linear_warp(1.0, alternative.first);
        candidates.emplace_back("head-height offset " + std::to_string(alternative.first) + " s", warp_frame);
      }
    if (o.coarse_rate_hz > 0)
      if (auto coarse = coarse_warp(mocap, kp, in.video_rate_hz, o.coarse_rate_hz, o.ctw)) candidates.emplace_back("coarse CTW", *coarse);
    progress("choosing between " + std::to_string(candidates.size()) + " starting warps", 0.07);
    McmcCameraOptions quick = cam_opts;
    quick.chains = 2;
    quick.iterations = std::max(400, cam_opts.iterations / 5);
    quick.screening_iterations = std::max(50, cam_opts.screening_iterations / 2);
    double best_distance = std::numeric_limits<double>::infinity();
    std::size_t best = 0;
    for (std::size_t c = 0; c < candidates.size() && candidates.size() > 1; ++c) {
      warp_frame = candidates[c].second;
      const std::vector<Correspondence> corr = correspondences();
      if (corr.size() < 6) continue;
      std::vector<Rigid3> starts = poses_around(corr, {2.5, 4.0, 6.0, 9.0}, 8, 0.8 * head_height);
      if (in.initial_cam_from_world) starts.insert(starts.begin(), *in.initial_cam_from_world);
      Result<CameraPoseEstimate> est = estimate_camera_mcmc(corr, intr, starts, quick);
      if (!est) continue;
      // Video frames the warp sends outside the mocap count as misses at the clamp, so that a
      // start cannot win by fitting a few frames well.
      const double inside = 1.0 - static_cast<double>(frames_outside()) / rows;
      const double score = inside * est->mean_distance_px + (1 - inside) * quick.clamp_px;
      if (score < best_distance) {
        best_distance = score;
        best = c;
        chosen_pose = est->camera.cam_from_world;
      }
    }
    warp_frame = candidates[best].second;
    rec.start = candidates[best].first;
    if (const int outside = frames_outside(); outside > rows / 2)
      return Status(ErrorCode::kFailedPrecondition, "most video frames fall outside the mocap in time (" + std::to_string(outside) +
                                                        " of " + std::to_string(rows) + "): no overlap to align");
    if (best != 0) rec.warnings.push_back("the head-height map was not the best start; used " + candidates[best].first);
  }

  // 3-5. Camera and warp, alternately.
  std::optional<Rigid3> pose = chosen_pose ? chosen_pose : in.initial_cam_from_world;
  for (int it = 0; it < o.max_iterations; ++it) {
    progress("round " + std::to_string(it + 1) + ": camera pose", 0.1 + 0.8 * it / o.max_iterations);
    IterationLog log;
    const std::vector<Correspondence> corr = correspondences();
    std::vector<Rigid3> starts;
    McmcCameraOptions co = cam_opts;
    if (pose && it > 0) {
      starts.push_back(*pose);
      co = warm_start(cam_opts, 2);
    } else {
      // A given pose may come from another world frame: it joins the search, it does not replace it.
      starts = poses_around(corr, {2.5, 4.0, 6.0, 9.0}, 8, 0.8 * head_height);
      if (pose) starts.insert(starts.begin(), *pose);
    }
    co.seed = cam_opts.seed + static_cast<std::uint32_t>(it);
    Result<CameraPoseEstimate> est = estimate_camera_mcmc(corr, intr, starts, co);
    if (!est) return est.status().with_context("camera pose");
    rec.camera = *est;
    intr = est->camera.intrinsics;
    pose = est->camera.cam_from_world;
    log.camera_distance_px = est->mean_distance_px;

    // Features: x, y of every joint. The mocap is sampled at the video rate so that the warp
    // runs diagonally at rate 1 and the step penalty can hold it steady. Video rows take the
    // cleaned detections; joints without one take the projection at the current warp, so that
    // they pull neither way.
    const CameraCalibration& cam = est->camera;
    const double mocap_per_video = mocap.rate_hz / in.video_rate_hz;  // mocap frames per Y row
    const int ycount = std::max(2, static_cast<int>(std::floor((mocap.frame_count - 1) / mocap_per_video)) + 1);
    RowMatrixXd Y(ycount, 2 * kJointCount), X(rows, 2 * kJointCount);
    for (int y = 0; y < ycount; ++y) {
      const Projected p = project_at(mocap, cam, y * mocap_per_video);
      for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Vector2d v = p.ok[static_cast<std::size_t>(j)] ? p.px[static_cast<std::size_t>(j)] : Eigen::Vector2d(intr.cx_px, intr.cy_px);
        Y(y, 2 * j) = v.x();
        Y(y, 2 * j + 1) = v.y();
      }
    }
    for (int r = 0; r < rows; ++r) {
      const Projected p = project_at(mocap, cam, warp_frame[static_cast<std::size_t>(r)]);
      for (int j = 0; j < kJointCount; ++j) {
        const Keypoint2& k = kp.keypoints[KeypointSequence::at(r, joint_at(j))];
        Eigen::Vector2d v = k.confidence > 0 ? Eigen::Vector2d(k.x_px, k.y_px) : p.px[static_cast<std::size_t>(j)];
        if (!std::isfinite(v.x()) || !std::isfinite(v.y())) v = Eigen::Vector2d(intr.cx_px, intr.cy_px);
        X(r, 2 * j) = v.x();
        X(r, 2 * j + 1) = v.y();
      }
    }
    progress("round " + std::to_string(it + 1) + ": time warp", 0.1 + 0.8 * (it + 0.5) / o.max_iterations);
    std::vector<double> warp_y(static_cast<std::size_t>(rows));
    for (int r = 0; r < rows; ++r) warp_y[static_cast<std::size_t>(r)] = warp_frame[static_cast<std::size_t>(r)] / mocap_per_video;
    CtwOptions ctw_opts = o.ctw;
    ctw_opts.band_radius = std::max(2, static_cast<int>(o.band_s * in.video_rate_hz));
    const WarpPath initial = path_from_warp(warp_y, ycount);
    Result<CtwResult> warp = ctw(X, Y, ctw_opts, &initial);
    if (!warp) return warp.status().with_context("canonical time warping");
    log.ctw_iterations = warp->iterations;
    const std::vector<double> next = smooth_warp(warp_centre(warp->path, rows), o.warp_smoothing_frames);
    double change = 0;
    for (int r = 0; r < rows; ++r) {
      const double f = next[static_cast<std::size_t>(r)] * mocap_per_video;
      change += std::abs(f - warp_frame[static_cast<std::size_t>(r)]);
      warp_frame[static_cast<std::size_t>(r)] = f;
    }
    log.warp_change_frames = change / rows / mocap_per_video;
    rec.history.push_back(log);
    if (log.warp_change_frames < o.converged_warp_frames) {
      rec.converged = true;
      break;
    }
  }
  // Final camera on the final warp (local refinement of the last pose).
  progress("final camera", 0.9);
  {
    Result<CameraPoseEstimate> est = estimate_camera_mcmc(correspondences(), intr, {*pose}, warm_start(cam_opts, 1));
    if (est && est->mean_distance_px <= rec.camera.mean_distance_px) rec.camera = *est;
  }
  if (!rec.converged) rec.warnings.push_back("the warp had not settled after " + std::to_string(o.max_iterations) + " rounds");

  // 6. Per-frame offset (and scale): projections and detections of every frame.
  std::vector<Projected> projected(static_cast<std::size_t>(rows));
  std::vector<FramePairs> pairs(static_cast<std::size_t>(rows));
  auto pair_up = [&](const CameraCalibration& camera) {
    for (int r = 0; r < rows; ++r) {
      const auto ru = static_cast<std::size_t>(r);
      projected[ru] = project_at(mocap, camera, warp_frame[ru]);
      for (int j = 0; j < kJointCount; ++j) {
        const auto k = static_cast<std::size_t>(j);
        const Keypoint2& d = kp.keypoints[KeypointSequence::at(r, joint_at(j))];
        pairs[ru].projected_px[k] = projected[ru].px[k];
        pairs[ru].detected_px[k] = {d.x_px, d.y_px};
        pairs[ru].usable[k] = projected[ru].ok[k] && usable(r, joint_at(j));
      }
    }
    return fit_frame_corrections(pairs, o.frame_offset);
  };
  // Mean clamped distance after the per-frame corrections: what the output will show.
  auto corrected_distance = [&](const std::vector<FrameCorrection>& corrections) {
    double sum = 0;
    int n = 0;
    for (std::size_t r = 0; r < pairs.size(); ++r)
      for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k)
        if (pairs[r].usable[k]) {
          sum += std::min((pairs[r].detected_px[k] - corrections[r].apply(pairs[r].projected_px[k])).norm(), cam_opts.clamp_px);
          ++n;
        }
    return n ? sum / n : 0.0;
  };
  // The video performer may stand elsewhere than the mocap performer did (another take, another
  // person): refit the camera under the per-frame offsets and keep it if the output fits better.
  progress("camera under frame offsets", 0.95);
  std::vector<FrameCorrection> corrections = pair_up(rec.camera.camera);
  double best_distance_after = corrected_distance(corrections);
  for (int round = 0; round < o.offset_camera_rounds; ++round) {
    Result<CameraPoseEstimate> est =
        estimate_camera_mcmc(correspondences(&corrections), intr, {rec.camera.camera.cam_from_world}, warm_start(cam_opts, 1));
    if (!est) break;
    std::vector<FrameCorrection> next = pair_up(est->camera);
    const double distance = corrected_distance(next);
    // The first refit must gain clearly (not just fit the detector's bias); later ones keep going.
    if (distance >= (round == 0 ? 0.98 : 0.995) * best_distance_after) break;
    best_distance_after = distance;
    rec.camera = *est;
    corrections = std::move(next);
  }
  corrections = pair_up(rec.camera.camera);

  // 7. Sub-frame refinement of the warp: DTW works on whole video frames, so in windows of
  // `refine_window_s` try small shifts of the mocap time and keep the one that fits best.
  if (o.refine_window_s > 0 && o.refine_shift_frames > 0) {
    progress("sub-frame warp", 0.97);
    const double mocap_per_video = mocap.rate_hz / in.video_rate_hz;
    const int window = std::max(10, static_cast<int>(o.refine_window_s * in.video_rate_hz));
    const int steps = 8;  // shifts of refine_shift_frames / steps
    // Cost of frame r at mocap frame f: clamped residuals after the frame's median offset.
    auto frame_cost = [&](int r, double f) {
      const Projected p = project_at(mocap, rec.camera.camera, f);
      std::vector<double> dx, dy;
      std::vector<std::size_t> used;
      for (int j = 0; j < kJointCount; ++j) {
        const auto k = static_cast<std::size_t>(j);
        if (!p.ok[k] || !usable(r, joint_at(j))) continue;
        const Keypoint2& d = kp.keypoints[KeypointSequence::at(r, joint_at(j))];
        dx.push_back(d.x_px - p.px[k].x());
        dy.push_back(d.y_px - p.px[k].y());
        used.push_back(k);
      }
      if (used.size() < 3) return std::pair<double, int>(0, 0);
      const Eigen::Vector2d offset(median_of(dx), median_of(dy));
      double sum = 0;
      for (std::size_t i = 0; i < used.size(); ++i) sum += std::min((Eigen::Vector2d(dx[i], dy[i]) - offset).norm(), cam_opts.clamp_px);
      return std::pair<double, int>(sum, static_cast<int>(used.size()));
    };
    std::vector<double> centre, shift;
    for (int start = 0; start < rows; start += window / 2) {
      const int end = std::min(rows, start + window);
      std::vector<double> cost(2 * steps + 1, 0);
      for (int s = -steps; s <= steps; ++s) {
        const double delta = o.refine_shift_frames * s / steps * mocap_per_video;
        for (int r = start; r < end; ++r) {
          const double f = warp_frame[static_cast<std::size_t>(r)] + delta;
          if (f < 0 || f > mocap.frame_count - 1) continue;
          cost[static_cast<std::size_t>(s + steps)] += frame_cost(r, f).first;
        }
      }
      const auto best = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
      double at = best - steps;
      if (cost[static_cast<std::size_t>(best)] > 0.997 * cost[static_cast<std::size_t>(steps)]) at = 0;  // flat: motion too slow to tell
      else if (best > 0 && best < 2 * steps) {  // parabola through the minimum and its neighbours
        const double a = cost[static_cast<std::size_t>(best - 1)], b = cost[static_cast<std::size_t>(best)], c = cost[static_cast<std::size_t>(best + 1)];
        if (a + c - 2 * b > 0) at += 0.5 * (a - c) / (a + c - 2 * b);
      }
      centre.push_back(0.5 * (start + end - 1));
      shift.push_back(o.refine_shift_frames * at / steps * mocap_per_video);
      if (end == rows) break;
    }
    for (int r = 0; r < rows; ++r) {
      const auto it = std::upper_bound(centre.begin(), centre.end(), static_cast<double>(r));
      const std::size_t hi = std::min(static_cast<std::size_t>(it - centre.begin()), centre.size() - 1);
      const std::size_t lo = hi > 0 ? hi - 1 : 0;
      const double u = hi == lo ? 0 : std::clamp((r - centre[lo]) / (centre[hi] - centre[lo]), 0.0, 1.0);
      double& f = warp_frame[static_cast<std::size_t>(r)];
      f = std::clamp(f + (1 - u) * shift[lo] + u * shift[hi], 0.0, mocap.frame_count - 1.0);
    }
    corrections = pair_up(rec.camera.camera);
  }
  rec.frames.resize(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) {
    const auto ru = static_cast<std::size_t>(r);
    FrameAlignment& fa = rec.frames[ru];
    fa.video_frame = kp.frame_index[ru];
    fa.mocap_time_s = mocap.start_time_s + warp_frame[ru] / mocap.rate_hz;
    fa.offset_px = corrections[ru].offset_px;
    fa.scale = corrections[ru].scale;
    const Projected& p = projected[ru];
    for (int j = 0; j < kJointCount; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const std::size_t idx = KeypointSequence::at(r, joint_at(j));
      fa.projected_px[k] = p.ok[k] ? corrections[ru].apply(p.px[k]) : Eigen::Vector2d(std::nan(""), std::nan(""));
      fa.flags[k] = rec.cleaned.flags[idx];
      fa.confidence[k] = kp.keypoints[idx].confidence;
      fa.residual_px[k] = (p.ok[k] && kp.keypoints[idx].confidence > 0)
                              ? static_cast<float>((Eigen::Vector2d(kp.keypoints[idx].x_px, kp.keypoints[idx].y_px) - fa.projected_px[k]).norm())
                              : -1.0f;
    }
  }
  progress("done", 1.0);
  return rec;
}

}  // namespace mvalign
