// The offline method as its stages in order (offline_stages.hpp says what each does).
#include "align/pipeline/offline_aligner.hpp"

#include <algorithm>

#include "align/pipeline/offline_stages.hpp"

namespace mvalign {
namespace {

// Step 2: the global map, from the sync box's timestamps or from head height.
Result<LinearTimeMap> global_map(const AlignContext& c, const AlignInput& in) {
  if (c.known_warp) return fit_time_map(c, *in.known_mocap_time_s);
  Result<LinearTimeMap> global =
      estimate_global_offset(mocap_head_height(c.mocap), video_head_height(c.keypoints(), c.video_rate_hz), c.options->temporal);
  if (!global) return global.status().with_context("global temporal alignment");
  return global;
}

// Known timing that puts video frames outside the mocap: said, and none of them fitted; refused
// when nothing is left.
Status check_known_warp(const AlignContext& c, const Warp& warp, std::vector<std::string>* warnings) {
  std::vector<char> outside(warp.size());
  for (std::size_t r = 0; r < warp.size(); ++r) outside[r] = warp[r] < 0 || warp[r] > c.mocap.frame_count - 1;
  const auto n = std::count(outside.begin(), outside.end(), 1);
  const std::string span = "the mocap's " + std::to_string(c.mocap.start_time_s) + "-" +
                           std::to_string(c.mocap.start_time_s + (c.mocap.frame_count - 1) / c.mocap.rate_hz) + " s";
  if (n == static_cast<long>(warp.size()))
    return Status(ErrorCode::kFailedPrecondition, "the known timing puts every video frame outside " + span + ": nothing to align");
  if (n > 0)
    warnings->push_back("the known timing puts " + std::to_string(n) + " video frames outside " + span + " (frames " + frame_ranges(c, outside) +
                        "): no mocap to show there");
  return Status::ok();
}

// Where a warp puts the first and last video frames in mocap time [s].
void place(const AlignContext& c, const Warp& warp, StartHypothesis* h) {
  if (warp.empty()) return;
  h->first_mocap_s = c.mocap.start_time_s + warp.front() / c.mocap.rate_hz;
  h->last_mocap_s = c.mocap.start_time_s + warp.back() / c.mocap.rate_hz;
}

// Every start as a hypothesis (screen 0: not screened); the finalists' final fits are added by best_rounds.
std::vector<StartHypothesis> hypotheses_of(const AlignContext& c, const std::vector<StartCandidate>& candidates) {
  std::vector<StartHypothesis> out;
  for (const StartCandidate& s : candidates) {
    StartHypothesis h{s.name};
    place(c, s.warp, &h);
    h.screen_px = s.screen > 0 ? s.screen : NAN;
    out.push_back(std::move(h));
  }
  return out;
}

// Steps 3-5 from each finalist start; the best final fit wins, or with earliest_within_ratio the
// earliest of those about as good.
Result<Rounds> best_rounds(const AlignContext& c, std::vector<StartCandidate>& candidates, const std::vector<std::size_t>& finalists,
                           std::size_t* winner, std::vector<StartHypothesis>* hypotheses) {
  std::vector<std::pair<std::size_t, Rounds>> ran;
  int most_outside = 0;
  for (std::size_t i : finalists) {
    if (const int outside = frames_outside(c, candidates[i].warp); outside > c.rows() / 2) {
      most_outside = std::max(most_outside, outside);
      continue;
    }
    Result<Rounds> r = run_rounds(c, candidates[i].warp, candidates[i].pose);
    if (!r) {
      if (finalists.size() == 1) return r.status();
      continue;
    }
    (*hypotheses)[i].final_px = r->score;
    place(c, r->warp, &(*hypotheses)[i]);
    ran.emplace_back(i, std::move(*r));
  }
  // Those about as good as the best (only the best with the ratio 1); of them, the best fit at
  // the earliest place.
  double best_score = INFINITY;
  for (const auto& [i, r] : ran) best_score = std::min(best_score, r.score);
  const auto close = [&](const Rounds& r) { return r.score <= c.options->earliest_within_ratio * best_score; };
  const StartHypothesis* earliest = nullptr;
  for (const auto& [i, r] : ran)
    if (close(r) && (!earliest || (*hypotheses)[i].first_mocap_s < earliest->first_mocap_s)) earliest = &(*hypotheses)[i];
  std::optional<Rounds> best;
  for (auto& [i, r] : ran)
    if (close(r) && apart_s((*hypotheses)[i], *earliest) < c.options->distinct_place_s && (!best || r.score < best->score)) {
      best = std::move(r);
      *winner = i;
    }
  if (!best && most_outside > 0)
    return Status(ErrorCode::kFailedPrecondition, "most video frames fall outside the mocap in time (" + std::to_string(most_outside) + " of " +
                                                      std::to_string(c.rows()) + "): no overlap to align");
  if (!best) return Status(ErrorCode::kFailedPrecondition, "no starting warp gave a camera pose");
  return std::move(*best);
}

// Step 8: the line when the recordings are one performance (or the option says so), moved
// sub-frame, with the camera refitted on it; nothing when they are apart.
std::optional<RobustLine> together_line(const AlignContext& c, const Warp& warp, AlignmentRecord* rec) {
  const PairingCheck check = check_pairing(c, rec->camera.camera, warp);
  PairingResult& p = rec->pairing;
  p.line_share = check.share;
  p.line_px = check.line_px;
  p.warp_px = check.warp_px;
  p.together = c.options->pairing == "together" || check.together;
  p.reason = (c.options->pairing == "together" ? "asked for; " : "") + check.reason;
  if (!p.together) return std::nullopt;
  if (!check.together)
    rec->warnings.push_back("pairing together was asked for, but the data disagree: " + check.reason +
                            (check.off_line.empty() ? "" : "; video frames off the line: " + check.off_line));
  const RobustLine line = refine_line(c, rec->camera.camera, check.line);
  const CameraCalibration& cam = rec->camera.camera;
  Result<CameraPoseEstimate> est = estimate_camera_mcmc(camera_correspondences(c, line_warp(c, line)), cam.intrinsics, {cam.cam_from_world},
                                                        warm_start(c.camera, 1));
  if (est && est->mean_distance_px <= rec->camera.mean_distance_px) rec->camera = *est;
  return line;
}

// The line as a time map [s], and the video frames it puts outside the mocap.
void record_line(const AlignContext& c, const RobustLine& line, const Warp& warp, PairingResult* p) {
  p->line.scale = line.b / c.mocap.rate_hz;
  p->line.offset_s = c.mocap.start_time_s + line.a / c.mocap.rate_hz;
  p->line.drift_ppm = (p->line.scale - 1) * 1e6;
  p->line.confidence = p->line_share;
  for (double f : warp) {
    p->rows_before_mocap += f < 0;
    p->rows_after_mocap += f > c.mocap.frame_count - 1;
  }
}

}  // namespace

// Messages name the settings keys (align/options_table.cpp).
Status OfflineAlignOptions::check() const {
  MVALIGN_RETURN_IF_ERROR(clean.check().with_context("offline.clean"));
  MVALIGN_RETURN_IF_ERROR(temporal.check().with_context("offline.temporal"));
  MVALIGN_RETURN_IF_ERROR(camera.check().with_context("offline.mcmc"));
  MVALIGN_RETURN_IF_ERROR(ctw.check().with_context("offline.ctw"));
  MVALIGN_RETURN_IF_ERROR(frame_offset.check().with_context("offline.frame_offset"));
  MVALIGN_RETURN_IF_ERROR(camera_starts.check().with_context("offline.camera_starts"));
  if (max_iterations < 1) return invalid_argument("offline.max_iterations must be >= 1");
  if (!(ctw_alternative_regularisation >= 0 && ctw_alternative_regularisation < 1) || !(ctw_alternative_ratio > 0))
    return invalid_argument("offline.ctw_alternative_regularisation must be in [0, 1) and offline.ctw_alternative_ratio > 0");
  if (!(converged_warp_frames > 0)) return invalid_argument("offline.converged_warp_frames must be > 0");
  if (offset_camera_rounds < 0) return invalid_argument("offline.offset_camera_rounds must be >= 0");
  if (!(refine_window_s >= 0 && refine_shift_frames >= 0 && refine_shift_frames <= 10))
    return invalid_argument("offline.refine_window_s must be >= 0 and offline.refine_shift_frames in [0, 10]");
  if (camera_frames < 2) return invalid_argument("offline.camera_frames must be >= 2");
  if (!(finalist_ratio >= 1) || max_finalists < 1) return invalid_argument("offline.finalist_ratio must be >= 1 and offline.max_finalists >= 1");
  if (!((rival_screen_ratio == 0 || rival_screen_ratio >= finalist_ratio) && distinct_place_s > 0 && earliest_within_ratio >= 1))
    return invalid_argument("offline.rival_screen_ratio must be 0 or >= offline.finalist_ratio, offline.distinct_place_s > 0 and "
                            "offline.earliest_within_ratio >= 1");
  if (!(band_s > 0)) return invalid_argument("offline.band_s must be > 0");
  if (!(warp_smoothing_s >= 0 && warp_smoothing_s <= 10 && warp_cliff_s > 0))
    return invalid_argument("offline.warp_smoothing_s must be in [0, 10] s and offline.warp_cliff_s > 0");
  if (!(mocap_max_gap_s >= 0 && coarse_rate_hz >= 0)) return invalid_argument("offline.mocap_max_gap_s and offline.coarse_rate_hz must be >= 0");
  if (!(min_detection_confidence >= 0 && min_detection_confidence <= 1)) return invalid_argument("offline.min_detection_confidence must be in [0, 1]");
  if (pairing != "auto" && pairing != "together" && pairing != "apart")
    return invalid_argument("offline.pairing must be auto, together or apart, not '" + pairing + "'");
  if (!(together_tolerance_frames > 0 && together_min_share > 0 && together_min_share <= 1 && together_max_rate_error > 0 &&
        together_max_cost_ratio >= 1 && together_stretch_s > 0 && together_max_stretch_ratio >= 1 && together_drift_chi2 >= 0))
    return invalid_argument("offline.together_*: tolerance_frames, max_rate_error and stretch_s must be > 0, min_share in (0, 1], "
                            "max_cost_ratio and max_stretch_ratio >= 1, drift_chi2 >= 0");
  if (!(credible_max_residual_share > 0 && credible_max_time_contrast > 0 && credible_min_camera_inliers >= 0 && credible_min_camera_inliers <= 1))
    return invalid_argument("offline.credible_max_residual_share and credible_max_time_contrast must be > 0, credible_min_camera_inliers in [0, 1]");
  return Status::ok();
}

Result<AlignmentRecord> align_offline(const AlignInput& in, const OfflineAlignOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  MVALIGN_RETURN_IF_ERROR(check_align_input(in));
  AlignmentRecord rec;
  Result<AlignContext> context = make_align_context(in, o);
  if (!context) return context.status();
  const AlignContext& c = *context;

  c.progress("global temporal alignment", 0.05);
  Result<LinearTimeMap> global = global_map(c, in);
  if (!global) return global.status();
  rec.global = *global;
  if (rec.global.confidence < o.min_temporal_confidence)
    rec.warnings.push_back("global temporal alignment is ambiguous (confidence " + std::to_string(rec.global.confidence) + ")");
  if (c.focal_guessed) rec.warnings.push_back("focal length estimated (no camera intrinsics given)");
  const Warp first = c.known_warp ? known_warp(c, *in.known_mocap_time_s) : linear_warp(c, rec.global.scale, rec.global.offset_s);
  if (c.known_warp) MVALIGN_RETURN_IF_ERROR(check_known_warp(c, first, &rec.warnings));

  std::vector<StartCandidate> candidates = start_candidates(c, rec.global, first);
  c.progress("choosing between " + std::to_string(candidates.size()) + " starting warps", 0.07);
  const std::vector<std::size_t> finalists = screen_starts(c, &candidates);
  std::size_t winner = 0;
  std::vector<StartHypothesis> hypotheses = hypotheses_of(c, candidates);
  Result<Rounds> rounds = best_rounds(c, candidates, finalists, &winner, &hypotheses);
  if (!rounds) return rounds.status();
  std::rotate(hypotheses.begin(), hypotheses.begin() + static_cast<std::ptrdiff_t>(winner), hypotheses.begin() + static_cast<std::ptrdiff_t>(winner) + 1);
  rec.hypotheses = std::move(hypotheses);
  rec.camera = rounds->camera;
  rec.history = std::move(rounds->history);
  rec.converged = rounds->converged;
  rec.start = candidates[winner].name;
  if (winner != 0) rec.warnings.push_back("the head-height map was not the best start; used " + candidates[winner].name);
  if (!rec.converged) rec.warnings.push_back("the warp had not settled after " + std::to_string(o.max_iterations) + " rounds");

  Warp warp = std::move(rounds->warp);
  rec.pairing.asked = c.known_warp ? "known" : o.pairing;
  std::optional<RobustLine> line;
  if (!c.known_warp && o.pairing != "apart") {
    c.progress("recorded together?", 0.93);
    line = together_line(c, warp, &rec);
    if (line) warp = line_warp(c, *line);
  }
  c.progress("camera under frame offsets", 0.95);
  rec.camera = refit_under_offsets(c, warp, rec.camera);
  if (line) {
    line = refine_line(c, rec.camera.camera, *line);
    warp = line_warp(c, *line);
    record_line(c, *line, warp, &rec.pairing);
  } else if (!c.known_warp && o.refine_window_s > 0 && o.refine_shift_frames > 0) {
    c.progress("sub-frame warp", 0.97);
    warp = refine_subframe(c, rec.camera.camera, std::move(warp));
  }
  const FramePairing pairing = pair_frames(c, rec.camera.camera, warp);
  rec.credibility = assess_credibility(c, rec.camera, warp, pairing);
  rec.frames = assemble_frames(c, warp, pairing);
  rec.cleaned = std::move(context->cleaned);
  c.progress("done", 1.0);
  return rec;
}

}  // namespace mvalign
