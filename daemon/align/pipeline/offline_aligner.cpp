// The offline method as its stages in order (offline_stages.hpp says what each does).
#include "align/pipeline/offline_aligner.hpp"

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

// Steps 3-5 from each finalist start; the best final fit wins.
Result<Rounds> best_rounds(const AlignContext& c, std::vector<StartCandidate>& candidates, const std::vector<std::size_t>& finalists,
                           std::size_t* winner) {
  std::optional<Rounds> best;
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
    if (!best || r->score < best->score) {
      best = std::move(*r);
      *winner = i;
    }
  }
  if (!best && most_outside > 0)
    return Status(ErrorCode::kFailedPrecondition, "most video frames fall outside the mocap in time (" + std::to_string(most_outside) + " of " +
                                                      std::to_string(c.rows()) + "): no overlap to align");
  if (!best) return Status(ErrorCode::kFailedPrecondition, "no starting warp gave a camera pose");
  return std::move(*best);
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
  if (!(converged_warp_frames > 0)) return invalid_argument("offline.converged_warp_frames must be > 0");
  if (offset_camera_rounds < 0) return invalid_argument("offline.offset_camera_rounds must be >= 0");
  if (!(refine_window_s >= 0 && refine_shift_frames >= 0 && refine_shift_frames <= 10))
    return invalid_argument("offline.refine_window_s must be >= 0 and offline.refine_shift_frames in [0, 10]");
  if (camera_frames < 2) return invalid_argument("offline.camera_frames must be >= 2");
  if (!(finalist_ratio >= 1) || max_finalists < 1) return invalid_argument("offline.finalist_ratio must be >= 1 and offline.max_finalists >= 1");
  if (!(band_s > 0)) return invalid_argument("offline.band_s must be > 0");
  if (!(warp_smoothing_s >= 0 && warp_smoothing_s <= 10 && warp_cliff_s > 0))
    return invalid_argument("offline.warp_smoothing_s must be in [0, 10] s and offline.warp_cliff_s > 0");
  if (!(mocap_max_gap_s >= 0 && coarse_rate_hz >= 0)) return invalid_argument("offline.mocap_max_gap_s and offline.coarse_rate_hz must be >= 0");
  if (!(min_detection_confidence >= 0 && min_detection_confidence <= 1)) return invalid_argument("offline.min_detection_confidence must be in [0, 1]");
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

  std::vector<StartCandidate> candidates = start_candidates(c, rec.global, first);
  c.progress("choosing between " + std::to_string(candidates.size()) + " starting warps", 0.07);
  const std::vector<std::size_t> finalists = screen_starts(c, &candidates);
  std::size_t winner = 0;
  Result<Rounds> rounds = best_rounds(c, candidates, finalists, &winner);
  if (!rounds) return rounds.status();
  rec.camera = rounds->camera;
  rec.history = std::move(rounds->history);
  rec.converged = rounds->converged;
  rec.start = candidates[winner].name;
  if (winner != 0) rec.warnings.push_back("the head-height map was not the best start; used " + candidates[winner].name);
  if (!rec.converged) rec.warnings.push_back("the warp had not settled after " + std::to_string(o.max_iterations) + " rounds");

  c.progress("camera under frame offsets", 0.95);
  rec.camera = refit_under_offsets(c, rounds->warp, rec.camera);
  Warp warp = std::move(rounds->warp);
  if (!c.known_warp && o.refine_window_s > 0 && o.refine_shift_frames > 0) {
    c.progress("sub-frame warp", 0.97);
    warp = refine_subframe(c, rec.camera.camera, std::move(warp));
  }
  rec.frames = assemble_frames(c, warp, pair_frames(c, rec.camera.camera, warp));
  rec.cleaned = std::move(context->cleaned);
  c.progress("done", 1.0);
  return rec;
}

}  // namespace mvalign
