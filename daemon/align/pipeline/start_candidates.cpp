// The first warps the offline method may start from, and the short camera search that screens
// them. A start that fits a little better at first may settle much worse (a prefix of a session,
// live: the head-height map sends its last frames past the mocap that has arrived and loses the
// screen to a coarse warp that settles 1-3 s wrong), so the close ones all run every round.
#include <algorithm>
#include <cmath>

#include "align/pipeline/offline_stages.hpp"

namespace mvalign {
namespace {

// Torso-normalised detections (neck at the origin), one row per sampled keypoint row.
RowMatrixXd torso_features(const KeypointSequence& kp, const std::vector<int>& sample_rows) {
  RowMatrixXd X(static_cast<Eigen::Index>(sample_rows.size()), 2 * kJointCount);
  X.setZero();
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
  return X;
}

// Body-centred mocap joints (pelvis at the origin), `count` rows at `rate_hz`.
RowMatrixXd body_features(const MocapSequence& mocap, int count, double rate_hz) {
  RowMatrixXd Y(count, 3 * kJointCount);
  Y.setZero();
  const auto lhip = static_cast<std::size_t>(index(Joint::kLHip)), rhip = static_cast<std::size_t>(index(Joint::kRHip));
  for (int k = 0; k < count; ++k) {
    std::array<Eigen::Vector3d, kJointCount> joints;
    std::array<bool, kJointCount> valid;
    mocap_joints_at(mocap, k * mocap.rate_hz / rate_hz, &joints, &valid);
    if (!valid[lhip] || !valid[rhip]) continue;
    const Eigen::Vector3d pelvis = 0.5 * (joints[lhip] + joints[rhip]);
    for (int j = 0; j < kJointCount; ++j)
      if (valid[static_cast<std::size_t>(j)]) Y.row(k).segment<3>(3 * j) = joints[static_cast<std::size_t>(j)] - pelvis;
  }
  return Y;
}

}  // namespace

std::optional<Warp> coarse_warp(const AlignContext& c) {
  const double rate_hz = c.options->coarse_rate_hz;
  const KeypointSequence& kp = c.keypoints();
  const int stride = std::max(1, static_cast<int>(std::lround(c.video_rate_hz / rate_hz)));
  const int rows = kp.frame_count();
  std::vector<int> sample_rows;
  for (int r = 0; r < rows; r += stride) sample_rows.push_back(r);
  const int nm = static_cast<int>(c.mocap.duration_s() * rate_hz);
  if (sample_rows.size() < 10 || nm < 10) return std::nullopt;
  CtwOptions o = c.options->ctw;
  o.band_radius = 0;  // the whole plane: nothing is known yet
  Result<CtwResult> w = ctw(torso_features(kp, sample_rows), body_features(c.mocap, nm, rate_hz), o);
  if (!w) return std::nullopt;
  const std::vector<double> centre = warp_centre(w->path, static_cast<int>(sample_rows.size()));
  Warp out(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) {
    const double pos = static_cast<double>(r) / stride;
    const auto a = std::min(static_cast<std::size_t>(pos), centre.size() - 1);
    const auto b = std::min(a + 1, centre.size() - 1);
    const double f = std::clamp(pos - static_cast<double>(a), 0.0, 1.0);
    out[static_cast<std::size_t>(r)] = ((1 - f) * centre[a] + f * centre[b]) * c.mocap.rate_hz / rate_hz;
  }
  return out;
}

std::vector<StartCandidate> start_candidates(const AlignContext& c, const LinearTimeMap& global, const Warp& first) {
  std::vector<StartCandidate> out;
  out.push_back({c.known_warp ? "sync-box timestamps" : "head-height offset " + std::to_string(global.offset_s) + " s", first,
                 c.initial_cam_from_world, 0});
  if (c.known_warp) return out;
  if (global.confidence < c.options->ambiguous_confidence) {
    // The peaks compete on equal terms: each at rate 1, the best one too (its fitted rate, from
    // a short or repetitive stretch, may be the reason it loses: 0.972 on 20 s of a routine done
    // twice). Not when the rate is far from 1: another tempo.
    if (c.options->best_peak_at_rate_1 && global.scale != 1.0 && std::abs(global.scale - 1.0) <= 0.05)
      out.push_back({"head-height offset " + std::to_string(global.offset_s) + " s at rate 1", linear_warp(c, 1.0, global.offset_s),
                     c.initial_cam_from_world, 0});
    for (const auto& alternative : global.alternatives)
      out.push_back({"head-height offset " + std::to_string(alternative.first) + " s", linear_warp(c, 1.0, alternative.first),
                     c.initial_cam_from_world, 0});
  }
  if (c.options->coarse_rate_hz > 0)
    if (std::optional<Warp> coarse = coarse_warp(c)) out.push_back({"coarse CTW", std::move(*coarse), c.initial_cam_from_world, 0});
  return out;
}

std::vector<std::size_t> screen_starts(const AlignContext& c, std::vector<StartCandidate>* candidates) {
  if (candidates->size() <= 1) return {0};
  McmcCameraOptions quick = c.camera;
  quick.chains = 2;
  quick.iterations = std::max(400, c.camera.iterations / 5);
  quick.screening_iterations = std::max(50, c.camera.screening_iterations / 2);
  std::vector<std::size_t> finalists;
  for (std::size_t i = 0; i < candidates->size(); ++i) {
    StartCandidate& s = (*candidates)[i];
    const std::vector<Correspondence> corr = camera_correspondences(c, s.warp);
    if (corr.size() < 6) continue;
    std::vector<Rigid3> starts = camera_starts(corr, c.options->camera_starts, c.head_height_m);
    if (c.initial_cam_from_world) starts.insert(starts.begin(), *c.initial_cam_from_world);
    Result<CameraPoseEstimate> est = estimate_camera_mcmc(corr, c.intrinsics, starts, quick);
    if (!est) continue;
    s.screen = start_score(c, s.warp, est->mean_distance_px);
    s.pose = est->camera.cam_from_world;
    finalists.push_back(i);
  }
  if (finalists.empty()) return {0};
  const auto screen = [&](std::size_t i) { return (*candidates)[i].screen; };
  std::sort(finalists.begin(), finalists.end(), [&](std::size_t a, std::size_t b) { return screen(a) < screen(b); });
  // Apart: the first or the last video frame this far apart in mocap time [mocap frames].
  const double apart = c.options->distinct_place_s * c.mocap.rate_hz;
  const auto place_of = [&](std::size_t i) { const Warp& w = (*candidates)[i].warp; return std::make_pair(w.front(), w.back()); };
  const auto apart_from = [&](std::size_t i, std::size_t j) {
    const auto [f1, l1] = place_of(i);
    const auto [f2, l2] = place_of(j);
    return std::max(std::abs(f1 - f2), std::abs(l1 - l2)) >= apart;
  };
  const auto max_finalists = static_cast<std::size_t>(std::max(1, c.options->max_finalists));
  std::vector<std::size_t> chosen = {finalists[0]};
  // The best start at another place first, then the closest screens.
  for (std::size_t k = 1; c.options->rival_screen_ratio > 0 && k < finalists.size() && chosen.size() < max_finalists; ++k)
    if (apart_from(finalists[k], finalists[0]) && screen(finalists[k]) <= c.options->rival_screen_ratio * screen(finalists[0])) {
      chosen.push_back(finalists[k]);
      break;
    }
  for (std::size_t k = 1; k < finalists.size() && chosen.size() < max_finalists; ++k)
    if (std::find(chosen.begin(), chosen.end(), finalists[k]) == chosen.end() && screen(finalists[k]) <= c.options->finalist_ratio * screen(finalists[0]))
      chosen.push_back(finalists[k]);
  return chosen;
}

}  // namespace mvalign
