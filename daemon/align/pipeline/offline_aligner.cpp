#include "align/pipeline/offline_aligner.hpp"

#include <algorithm>
#include <cmath>

#include "align/pipeline/subframe_shift.hpp"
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

// The linear map a known warp follows (least squares), with full confidence.
LinearTimeMap fit_time_map(const KeypointSequence& kp, double video_rate_hz, const std::vector<double>& mocap_time_s) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t r = 0; r < mocap_time_s.size(); ++r) {
    const double x = static_cast<double>(kp.frame_index[r]) / video_rate_hz, y = mocap_time_s[r];
    n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  LinearTimeMap map;
  const double det = n * sxx - sx * sx;
  map.scale = det > 0 ? (n * sxy - sx * sy) / det : 1.0;
  map.offset_s = n > 0 ? (sy - map.scale * sx) / n : 0.0;
  map.drift_ppm = (map.scale - 1) * 1e6;
  map.confidence = 1;
  return map;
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
  if (!(finalist_ratio >= 1) || max_finalists < 1) return invalid_argument("finalist_ratio must be >= 1 and max_finalists >= 1");
  if (!(band_s > 0)) return invalid_argument("band_s must be > 0");
  if (!(warp_smoothing_s >= 0 && warp_smoothing_s <= 10 && warp_cliff_s > 0)) return invalid_argument("warp_smoothing_s must be in [0, 10] s and warp_cliff_s > 0");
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

  // 2. Global temporal alignment: from the sync box's timestamps, or from head height.
  progress("global temporal alignment", 0.05);
  const bool known_warp = in.known_mocap_time_s != nullptr;
  if (known_warp) {
    if (static_cast<int>(in.known_mocap_time_s->size()) != rows) return invalid_argument("the known warp needs one mocap time per keypoint row");
    rec.global = fit_time_map(kp, in.video_rate_hz, *in.known_mocap_time_s);
  } else {
    const SampledSignal hm = mocap_head_height(mocap);
    const SampledSignal hv = video_head_height(kp, in.video_rate_hz);
    Result<LinearTimeMap> global = estimate_global_offset(hm, hv, o.temporal);
    if (!global) return global.status().with_context("global temporal alignment");
    rec.global = *global;
  }
  if (rec.global.confidence < o.min_temporal_confidence)
    rec.warnings.push_back("global temporal alignment is ambiguous (confidence " + std::to_string(rec.global.confidence) + ")");
  std::vector<double> warp_frame(static_cast<std::size_t>(rows));  // mocap frame per keypoint row
  auto set_linear_warp = [&](double scale, double offset_s) {
    for (int r = 0; r < rows; ++r)
      warp_frame[static_cast<std::size_t>(r)] = (scale * video_time(r) + offset_s - mocap.start_time_s) * mocap.rate_hz;
  };
  set_linear_warp(rec.global.scale, rec.global.offset_s);
  if (known_warp)
    for (int r = 0; r < rows; ++r) warp_frame[static_cast<std::size_t>(r)] = ((*in.known_mocap_time_s)[static_cast<std::size_t>(r)] - mocap.start_time_s) * mocap.rate_hz;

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
  // Video frames the warp sends outside the mocap count as misses at the clamp, so that a start
  // cannot win by fitting a few frames well.
  auto score_of = [&](double mean_distance_px) {
    const double inside = 1.0 - static_cast<double>(frames_outside()) / rows;
    return inside * mean_distance_px + (1 - inside) * cam_opts.clamp_px;
  };

  // 3-5. Camera and warp, alternately, from the first warp in warp_frame (left at the result),
  // then the final camera on the final warp.
  struct Rounds {
    CameraPoseEstimate camera;
    std::vector<IterationLog> history;
    bool converged = false;
    double score = 0;  // score_of the final camera
  };
  auto run_rounds = [&](std::optional<Rigid3> pose) -> Result<Rounds> {
    Rounds out;
    Intrinsics ri = intr;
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
      Result<CameraPoseEstimate> est = estimate_camera_mcmc(corr, ri, starts, co);
      if (!est) return est.status().with_context("camera pose");
      out.camera = *est;
      ri = est->camera.intrinsics;
      pose = est->camera.cam_from_world;
      log.camera_distance_px = est->mean_distance_px;
      if (known_warp) {  // the camera on the known warp is all there is to fit
        out.converged = true;
        out.history.push_back(log);
        break;
      }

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
          const Eigen::Vector2d v = p.ok[static_cast<std::size_t>(j)] ? p.px[static_cast<std::size_t>(j)] : Eigen::Vector2d(ri.cx_px, ri.cy_px);
          Y(y, 2 * j) = v.x();
          Y(y, 2 * j + 1) = v.y();
        }
      }
      for (int r = 0; r < rows; ++r) {
        const Projected p = project_at(mocap, cam, warp_frame[static_cast<std::size_t>(r)]);
        for (int j = 0; j < kJointCount; ++j) {
          const Keypoint2& k = kp.keypoints[KeypointSequence::at(r, joint_at(j))];
          Eigen::Vector2d v = k.confidence > 0 ? Eigen::Vector2d(k.x_px, k.y_px) : p.px[static_cast<std::size_t>(j)];
          if (!std::isfinite(v.x()) || !std::isfinite(v.y())) v = Eigen::Vector2d(ri.cx_px, ri.cy_px);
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
      const std::vector<double> next = smooth_warp(warp_centre(warp->path, rows), static_cast<int>(std::lround(o.warp_smoothing_s * in.video_rate_hz)),
                                                     o.warp_cliff_s * in.video_rate_hz);
      double change = 0;
      for (int r = 0; r < rows; ++r) {
        const double f = next[static_cast<std::size_t>(r)] * mocap_per_video;
        change += std::abs(f - warp_frame[static_cast<std::size_t>(r)]);
        warp_frame[static_cast<std::size_t>(r)] = f;
      }
      log.warp_change_frames = change / rows / mocap_per_video;
      out.history.push_back(log);
      if (log.warp_change_frames < o.converged_warp_frames) {
        out.converged = true;
        break;
      }
    }
    Result<CameraPoseEstimate> est = estimate_camera_mcmc(correspondences(), ri, {*pose}, warm_start(cam_opts, 1));
    if (est && est->mean_distance_px <= out.camera.mean_distance_px) out.camera = *est;
    out.score = score_of(out.camera.mean_distance_px);
    return out;
  };

  {
    // Candidate first warps: the head-height map, its next-best peaks when it is ambiguous, and
    // the camera-free coarse CTW warp (which follows another performer's tempo). The camera fit
    // of a short search screens them; the close ones run every round and the final fit decides,
    // as a start that fits a little better at first may settle much worse (a prefix of a
    // session, live: the head-height map sends its last frames past the mocap that has arrived
    // and loses the screen to a coarse warp that settles 1-3 s wrong).
    struct Candidate {
      std::string name;
      std::vector<double> warp;
      std::optional<Rigid3> pose;  // of the screen
      double screen = 0;
    };
    std::vector<Candidate> candidates;
    candidates.push_back({known_warp ? "sync-box timestamps" : "head-height offset " + std::to_string(rec.global.offset_s) + " s", warp_frame,
                          in.initial_cam_from_world, 0});
    if (!known_warp && rec.global.confidence < o.ambiguous_confidence)
      for (const auto& alternative : rec.global.alternatives) {
        set_linear_warp(1.0, alternative.first);
        candidates.push_back({"head-height offset " + std::to_string(alternative.first) + " s", warp_frame, in.initial_cam_from_world, 0});
      }
    if (!known_warp && o.coarse_rate_hz > 0)
      if (auto coarse = coarse_warp(mocap, kp, in.video_rate_hz, o.coarse_rate_hz, o.ctw))
        candidates.push_back({"coarse CTW", *coarse, in.initial_cam_from_world, 0});
    progress("choosing between " + std::to_string(candidates.size()) + " starting warps", 0.07);
    std::vector<std::size_t> finalists{0};
    if (candidates.size() > 1) {
      McmcCameraOptions quick = cam_opts;
      quick.chains = 2;
      quick.iterations = std::max(400, cam_opts.iterations / 5);
      quick.screening_iterations = std::max(50, cam_opts.screening_iterations / 2);
      finalists.clear();
      for (std::size_t c = 0; c < candidates.size(); ++c) {
        warp_frame = candidates[c].warp;
        const std::vector<Correspondence> corr = correspondences();
        if (corr.size() < 6) continue;
        std::vector<Rigid3> starts = poses_around(corr, {2.5, 4.0, 6.0, 9.0}, 8, 0.8 * head_height);
        if (in.initial_cam_from_world) starts.insert(starts.begin(), *in.initial_cam_from_world);
        Result<CameraPoseEstimate> est = estimate_camera_mcmc(corr, intr, starts, quick);
        if (!est) continue;
        candidates[c].screen = score_of(est->mean_distance_px);
        candidates[c].pose = est->camera.cam_from_world;
        finalists.push_back(c);
      }
      if (finalists.empty()) finalists.push_back(0);
      std::sort(finalists.begin(), finalists.end(), [&](std::size_t a, std::size_t b) { return candidates[a].screen < candidates[b].screen; });
      const double cut = o.finalist_ratio * candidates[finalists[0]].screen;
      while (finalists.size() > std::max<std::size_t>(1, static_cast<std::size_t>(o.max_finalists)) || (finalists.size() > 1 && candidates[finalists.back()].screen > cut))
        finalists.pop_back();
    }
    std::optional<Rounds> best;
    std::size_t best_c = 0;
    std::vector<double> best_warp;
    int most_outside = 0;
    for (std::size_t c : finalists) {
      warp_frame = candidates[c].warp;
      if (const int outside = frames_outside(); outside > rows / 2) {
        most_outside = std::max(most_outside, outside);
        continue;
      }
      Result<Rounds> r = run_rounds(candidates[c].pose);
      if (!r) {
        if (finalists.size() == 1) return r.status();
        continue;
      }
      if (!best || r->score < best->score) {
        best = std::move(*r);
        best_c = c;
        best_warp = warp_frame;
      }
    }
    if (!best && most_outside > 0)
      return Status(ErrorCode::kFailedPrecondition, "most video frames fall outside the mocap in time (" + std::to_string(most_outside) +
                                                        " of " + std::to_string(rows) + "): no overlap to align");
    if (!best) return Status(ErrorCode::kFailedPrecondition, "no starting warp gave a camera pose");
    warp_frame = std::move(best_warp);
    rec.camera = best->camera;
    rec.history = std::move(best->history);
    rec.converged = best->converged;
    rec.start = candidates[best_c].name;
    intr = rec.camera.camera.intrinsics;
    if (best_c != 0) rec.warnings.push_back("the head-height map was not the best start; used " + candidates[best_c].name);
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
  if (!known_warp && o.refine_window_s > 0 && o.refine_shift_frames > 0) {
    progress("sub-frame warp", 0.97);
    const double mocap_per_video = mocap.rate_hz / in.video_rate_hz;
    const int window = std::max(10, static_cast<int>(o.refine_window_s * in.video_rate_hz));
    // Cost of frame r at mocap frame f: clamped residuals after the frame's median offset.
    auto frame_cost = [&](int r, double f) {
      const Projected p = project_at(mocap, rec.camera.camera, f);
      std::array<Eigen::Vector2d, kJointCount> detected;
      std::array<bool, kJointCount> use{};
      for (int j = 0; j < kJointCount; ++j) {
        const auto k = static_cast<std::size_t>(j);
        const Keypoint2& d = kp.keypoints[KeypointSequence::at(r, joint_at(j))];
        detected[k] = {d.x_px, d.y_px};
        use[k] = p.ok[k] && usable(r, joint_at(j));
      }
      return offset_fit_cost(detected, p.px, use, cam_opts.clamp_px);
    };
    std::vector<double> centre, shift;
    for (int start = 0; start < rows; start += window / 2) {
      const int end = std::min(rows, start + window);
      shift.push_back(mocap_per_video * best_shift([&](double s) {
        double sum = 0;
        for (int r = start; r < end; ++r) {
          const double f = warp_frame[static_cast<std::size_t>(r)] + s * mocap_per_video;
          if (f >= 0 && f <= mocap.frame_count - 1) sum += frame_cost(r, f);
        }
        return sum;
      }, o.refine_shift_frames));
      centre.push_back(0.5 * (start + end - 1));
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
