#include "align/options_table.hpp"

namespace mvalign {
namespace {

void bind_clean(SettingsTable* t, const std::string& p, KeypointCleanerOptions* o) {
  t->add(p + ".measurement_sd_px", &o->measurement_sd_px, "detector noise at confidence 1", "px");
  t->add(p + ".min_confidence", &o->min_confidence, "detections below this confidence count as missing");
  t->add(p + ".confidence_floor", &o->confidence_floor, "measurement noise scales by 1 / max(confidence, this)");
  t->add(p + ".acceleration_sd_px", &o->acceleration_sd_px, "Kalman process noise: random acceleration", "px / frame^2");
  t->add(p + ".gate_chi2", &o->gate_chi2, "Mahalanobis gate on innovations (chi-square(2) 99% = 9.21)");
  t->add(p + ".max_gap_frames", &o->max_gap_frames, "gaps up to this long are filled by the model", "video frames");
  t->add(p + ".reinit_after_rejections", &o->reinit_after_rejections, "consecutive rejections that restart a joint's track");
  t->add(p + ".swap_margin", &o->swap_margin, "a left/right swap must be this much cheaper (chi-square units)");
  t->add(p + ".smooth", &o->smooth, "RTS smoothing after the filter");
  t->add(p + ".symmetric_gate", &o->symmetric_gate, "with smoothing: outliers decided again against the smoothed track, then filtered and smoothed again");
}

void bind_temporal(SettingsTable* t, const std::string& p, GlobalTemporalOptions* o) {
  t->add(p + ".smoothing_s", &o->smoothing_s, "head height's moving average before differentiating", "s");
  t->add(p + ".min_overlap_fraction", &o->min_overlap_fraction, "a lag must overlap this share of the shorter signal");
  t->add(p + ".max_gap_s", &o->max_gap_s, "longer runs without head height are not interpolated", "s");
  t->add(p + ".max_abs_offset_s", &o->max_abs_offset_s, "search offsets up to this only; 0: any", "s");
  t->add(p + ".estimate_drift", &o->estimate_drift, "fit a clock rate from windowed correlations");
  t->add(p + ".drift_windows", &o->drift_windows, "windows of video for the drift fit");
  t->add(p + ".drift_search_s", &o->drift_search_s, "local lag search around the global lag", "s");
}

void bind_mcmc(SettingsTable* t, const std::string& p, McmcCameraOptions* o) {
  t->add(p + ".clamp_px", &o->clamp_px, "reprojection distances are clamped at this (the paper's 100 px)", "px");
  t->add(p + ".temperature_px", &o->temperature_px, "final temperature of the Gibbs likelihood", "px");
  t->add(p + ".start_temperature_px", &o->start_temperature_px, "first temperature; 0: 3 x the mean clamped distance at the start", "px");
  t->add(p + ".location_sd_m", &o->location_sd_m, "location diffusion (the paper's 500 mm)", "m");
  t->add(p + ".rotation_sd_deg", &o->rotation_sd_deg, "rotation diffusion (the paper's 1 degree)", "deg");
  t->add(p + ".location_move_probability", &o->location_move_probability, "share of location moves among location and rotation moves");
  t->add(p + ".chains", &o->chains, "chains run in full, from the best-screened starts");
  t->add(p + ".iterations", &o->iterations, "iterations per chain; the first half anneals");
  t->add(p + ".screening_iterations", &o->screening_iterations, "every start first runs this long");
  t->add(p + ".focal_sd_fraction", &o->focal_sd_fraction, "multiplicative focal-length diffusion (unknown cameras)");
  t->add(p + ".refine", &o->refine, "robust Levenberg-Marquardt refinement of the best sample");
  t->add(p + ".seed", &o->seed, "random seed (results are deterministic for one seed)");
}

void bind_ctw(SettingsTable* t, const std::string& p, CtwOptions* o) {
  t->add(p + ".cca_regularisation", &o->cca.regularisation, "CCA regularisation in [0, 1) (Zhou: 0 - 0.6)");
  t->add(p + ".cca_energy", &o->cca.energy, "canonical directions kept up to this share of the summed correlations");
  t->add(p + ".cca_max_dims", &o->cca.max_dims, "at most this many canonical directions; 0: no limit");
  t->add(p + ".max_iterations", &o->max_iterations, "CCA + DTW alternations at most");
  t->add(p + ".converged_change", &o->converged_change, "stop when the warp moves less than this (mean over rows)", "mocap rows");
  t->add(p + ".step_penalty", &o->step_penalty, "penalty on non-diagonal DTW steps, times the mean cost per cell along the last warp");
}

void bind_frame_offset(SettingsTable* t, const std::string& p, FrameOffsetOptions* o) {
  t->add(p + ".fit_scale", &o->fit_scale, "also a per-frame scale about the body (helps another performer, costs the same one)");
  t->add(p + ".scale_window_frames", &o->scale_window_frames, "median of the per-frame scale over +- this", "video frames");
  t->add(p + ".max_scale_change", &o->max_scale_change, "the scale stays within 1 +- this");
  t->add(p + ".min_joints", &o->min_joints, "fewer usable joints: no offset for that frame");
}

}  // namespace

void bind_offline_options(SettingsTable* t, const std::string& p, OfflineAlignOptions* o) {
  t->add(p + ".max_iterations", &o->max_iterations, "camera + warp rounds at most (the paper: 2-5 to a steady state)");
  t->add(p + ".converged_warp_frames", &o->converged_warp_frames, "stop when the warp moves less than this", "video frames");
  t->add(p + ".camera_frames", &o->camera_frames, "video frames, spread over the sequence, for the camera pose");
  t->add(p + ".min_detection_confidence", &o->min_detection_confidence, "detections below this confidence do not fit cameras or offsets");
  t->add(p + ".band_s", &o->band_s, "DTW band half-width around the current warp", "s");
  t->add(p + ".warp_smoothing_s", &o->warp_smoothing_s, "each round's warp is a local line over +- this", "s");
  t->add(p + ".warp_cliff_s", &o->warp_cliff_s, "... except where the warp leaves that line by more (rms): a jump, kept sharp", "s");
  t->add(p + ".mocap_max_gap_s", &o->mocap_max_gap_s, "mocap gaps up to this are interpolated", "s");
  t->add(p + ".min_temporal_confidence", &o->min_temporal_confidence, "a head-height map below this confidence is reported as ambiguous");
  t->add(p + ".ambiguous_confidence", &o->ambiguous_confidence, "below this confidence the next-best head-height offsets are starts too");
  t->add(p + ".coarse_rate_hz", &o->coarse_rate_hz, "rate of the camera-free coarse CTW start; 0: off", "Hz");
  t->add(p + ".finalist_ratio", &o->finalist_ratio, "starts whose screening fit is within this ratio of the best run every round");
  t->add(p + ".max_finalists", &o->max_finalists, "... at most this many (each costs a whole alignment)");
  t->add(p + ".rival_screen_ratio", &o->rival_screen_ratio, "... and the best start at another place in the mocap within this ratio (0: off)");
  t->add(p + ".best_peak_at_rate_1", &o->best_peak_at_rate_1, "an ambiguous head-height map's best peak also starts at rate 1 (its rate within 5% of 1)");
  t->add(p + ".distinct_place_s", &o->distinct_place_s, "... another place: this far from the best screen's", "s");
  t->add(p + ".earliest_within_ratio", &o->earliest_within_ratio, "finalists fitting within this ratio of the best: the earliest place wins (1: the best fit)");
  t->add(p + ".offset_camera_rounds", &o->offset_camera_rounds, "camera refits under the per-frame offsets; 0: off");
  t->add(p + ".refine_window_s", &o->refine_window_s, "sub-frame warp shift per window of this; 0: off", "s");
  t->add(p + ".refine_shift_frames", &o->refine_shift_frames, "largest sub-frame shift tried", "video frames");
  t->add(p + ".pairing", &o->pairing, "together (one performance, two recordings: the warp is a line), apart, or auto (decided from the data)");
  t->add(p + ".together_tolerance_frames", &o->together_tolerance_frames, "time-warp rows this close to the line lie on it", "video frames");
  t->add(p + ".together_min_share", &o->together_min_share, "auto: together needs at least this share of the warp on the line");
  t->add(p + ".together_max_rate_error", &o->together_max_rate_error, "auto: together needs |line rate - 1| at most this");
  t->add(p + ".credible_max_residual_share", &o->credible_max_residual_share, "credible: median residual after offsets at most this share of the body's size in the image");
  t->add(p + ".credible_max_time_contrast", &o->credible_max_time_contrast, "credible: the fit at most this x the fit with the mocap moved elsewhere in time");
  t->add(p + ".credible_min_camera_inliers", &o->credible_min_camera_inliers, "credible: at least this share of the camera's correspondences within clamp / 4");
  t->add(p + ".together_drift_chi2", &o->together_drift_chi2, "together: a clock drift only where it gains this deviance over rate 1 (chi-square(1) 0.999: 10.83)");
  t->add(p + ".together_stretch_s", &o->together_stretch_s, "auto: together needs no stretch this long off the line ...", "s");
  t->add(p + ".together_max_stretch_ratio", &o->together_max_stretch_ratio, "... to fit worse than this x the warp there");
  t->add(p + ".together_max_cost_ratio", &o->together_max_cost_ratio, "auto: together needs the line to fit at most this x the warp's distance");
  bind_clean(t, p + ".clean", &o->clean);
  bind_temporal(t, p + ".temporal", &o->temporal);
  bind_mcmc(t, p + ".mcmc", &o->camera);
  t->add(p + ".camera_starts.distances_m", &o->camera_starts.distances_m, "unknown viewpoint: camera searches start on rings at these distances", "m");
  t->add(p + ".camera_starts.azimuths", &o->camera_starts.azimuths, "starts per ring");
  t->add(p + ".camera_starts.head_share", &o->camera_starts.head_share, "start height as a share of the mocap's mean head height");
  bind_ctw(t, p + ".ctw", &o->ctw);
  t->add(p + ".ctw_alternative_regularisation", &o->ctw_alternative_regularisation,
         "> 0: each CTW round also tries this CCA regularisation, and keeps its warp where it differs by over a frame and fits clearly better after the offsets");
  t->add(p + ".ctw_alternative_ratio", &o->ctw_alternative_ratio, "... clearly: its distance within this ratio of the other's");
  bind_frame_offset(t, p + ".frame_offset", &o->frame_offset);
}

void bind_online_options(SettingsTable* t, OnlineAlignOptions* o) {
  const std::string a = "alignment";
  t->add(a + ".lag_frames", &o->lag_frames, "committed results trail the newest video frame by this: the latency", "video frames");
  t->add(a + ".mocap_wait_s", &o->mocap_wait_s, "video ahead of its live mocap: a frame's result waits this much more for its mocap, then goes out on the newest", "s of video");
  t->add(a + ".commit_smoothing_s", &o->commit_smoothing_s, "a result's warp is a line fitted to the committed warp over +- this, within the lag (at most half of it)", "s");
  t->add(a + ".acquire_s", &o->acquire_s, "video before the first alignment", "s");
  t->add(a + ".sync_acquire_s", &o->sync_acquire_s, "... with the warp known (a sync box, alignment.frame_sync): only the camera to fit", "s");
  t->add(a + ".frame_sync", &o->frame_sync, "frame-synchronised recordings, no sync box: video frame i is at mocap time T0 + frame_sync_offset_s + i / camera.video_rate_hz (T0: the reference's first frame); only the camera is fitted. Needs alignment.reference");
  t->add(a + ".frame_sync_offset_s", &o->frame_sync_offset_s, "... the mocap time of video frame 0 after the reference's first frame", "s");
  t->add(a + ".min_confidence", &o->min_confidence, "a first alignment whose head-height offset is less confident waits for more video (up to 3 x acquire_s)");
  t->add(a + ".min_inliers", &o->min_inliers, "... and one whose camera fits a smaller share of the joints within a quarter of the clamp");
  t->add(a + ".ambiguous_fit_ratio", &o->ambiguous_fit_ratio, "a runner-up start fitting within this ratio of the best at another place: wait for more video");
  t->add(a + ".ambiguous_apart_s", &o->ambiguous_apart_s, "... another place: this far away in mocap time", "s");
  t->add(a + ".newest_fit_ratio", &o->newest_fit_ratio, "a first alignment whose newest 5 s fit this much worse than all of it waits for more video");
  t->add(a + ".acquire_rival_screen_ratio", &o->acquire_rival_screen_ratio, "the first alignment's best start at another place runs if it screens within this ratio (0: as offline)");
  t->add(a + ".acquire_retry_s", &o->acquire_retry_s, "how often a waiting first alignment tries again", "s of video");
  t->add(a + ".announce_acquiring", &o->announce_acquiring, "until the first alignment, each frame lag_frames old gets an 'acquiring' result");
  t->add(a + ".window_s", &o->window_s, "sliding CTW window", "s");
  t->add(a + ".step_frames", &o->step_frames, "a CTW step every this many new video frames");
  t->add(a + ".band_s", &o->band_s, "DTW band around the predicted warp", "s");
  t->add(a + ".tempo_s", &o->tempo_s, "the window's mocap is sampled at the performer's tempo over this much committed warp", "s");
  t->add(a + ".window_ctw_iterations", &o->window_ctw_iterations, "CCA + DTW alternations per window step (one: the alternation goes on across steps)");
  t->add(a + ".window_alternative_regularisation", &o->window_alternative_regularisation, "> 0: each window step also tries this CCA regularisation, kept where it fits within offline.ctw_alternative_ratio of the other");
  t->add(a + ".limb_swap_ratio", &o->limb_swap_ratio, "each window's detections take the mirrored left/right labels of an arm or leg where they fit the mocap projected at the predicted warp below this share of the given ones (a detector's swapped legs); 0: off");
  t->add(a + ".open_end_tempo_ratio", &o->open_end_tempo_ratio, "each window's frames not yet committed are also tried on straight lines from the last committed frame at tempos 1 / this to this x the window's; the best fitting replaces the CTW warp there where it fits better (<= 1: off)");
  t->add(a + ".open_end_apart_s", &o->open_end_apart_s, "... a line within this of the CTW warp everywhere is not taken", "s");
  t->add(a + ".warp_lock", &o->lock.enabled, "live mocap: once the warp runs straight, frames are committed on its line (offset and clock drift) until the window estimates leave it");
  t->add(a + ".lock_evidence_back_s", &o->lock_evidence_back_s, "a window's estimate this far behind its end is the lock's evidence", "s");
  t->add(a + ".window_smoothing_s", &o->window_smoothing_s, "each window's path is a local line over +- this", "s");
  t->add(a + ".refine_s", &o->refine_s, "sub-frame refinement of each window over its last this much; 0: off", "s");
  t->add(a + ".camera_every_s", &o->camera_every_s, "camera refresh period", "s of video");
  t->add(a + ".camera_delay_frames", &o->camera_delay_frames, "a refresh takes effect this many video frames after it starts", "video frames");
  t->add(a + ".camera_history_s", &o->camera_history_s, "committed frames a refresh fits", "s");
  t->add(a + ".relocalise_history_s", &o->relocalise_history_s, "the camera is judged (and a relocalisation fits) on this much of the newest committed frames", "s");
  t->add(a + ".relocalise_ratio", &o->relocalise_ratio, "a residual this far over its running level means the camera moved");
  t->add(a + ".lost_ratio", &o->lost_ratio, "committed residuals this far above their level after acquisition: lost, acquire again");
  t->add(a + ".lost_floor_px", &o->lost_floor_px, "... and above this", "px");
  t->add(a + ".reacquire_s", &o->reacquire_s, "video after a loss before it is aligned afresh", "s");
  t->add(a + ".reacquire_before_s", &o->reacquire_before_s, "... on that video and up to this much before the loss", "s");
  t->add(a + ".reacquire_reach_s", &o->reacquire_reach_s, "... in the mocap within this of where the warp in use put that video", "s");
  t->add(a + ".reacquire_again_s", &o->reacquire_again_s, "if that kept the warp: the video since the loss alone, this long, against all the mocap", "s");
  t->add(a + ".reacquire_span_s", &o->reacquire_span_s, "... and, against a reference, the newest video through the loss up to this long: the one that fits since the loss better (0: off)", "s");
  t->add(a + ".reacquire_agree_s", &o->reacquire_agree_s, "a reacquired warp within this of the warp in use confirms it", "s");
  t->add(a + ".reacquire_better", &o->reacquire_better, "... else its fit must be below this share of the warp in use's to replace it");
  t->add(a + ".mocap_keep_s", &o->mocap_keep_s, "live mocap kept in memory", "s");
  t->add(a + ".max_video_gap_frames", &o->max_video_gap_frames, "a longer gap in the video's frame numbers restarts acquisition", "video frames");
  const std::string l = a + ".lock";
  t->add(l + ".fit_s", &o->lock.fit_s, "evidence kept for the line", "s of video");
  t->add(l + ".min_span_s", &o->lock.min_span_s, "evidence, first to last, before it locks", "s");
  t->add(l + ".max_residual_s", &o->lock.max_residual_s, "robust sd of the evidence about the line, to lock", "s");
  t->add(l + ".max_rate_error", &o->lock.max_rate_error, "|rate - 1| to lock", "mocap s per video s");
  t->add(l + ".min_inlier_share", &o->lock.min_inlier_share, "share of the evidence near the line, to lock");
  t->add(l + ".outlier_s", &o->lock.outlier_s, "evidence this close to the line is never an outlier", "s");
  t->add(l + ".unlock_s", &o->lock.unlock_s, "median departure of the newest estimates that breaks the lock", "s");
  t->add(l + ".unlock_window_s", &o->lock.unlock_window_s, "... over this much video", "s");
  SyncClockOptions* y = &o->sync;
  t->add("sync.camera_channel", &y->camera_channel, "the sync box's channel of the camera exposures (the LED code's output, where the LED is used)");
  t->add("sync.mocap_channel", &y->mocap_channel, "the sync box's channel of the mocap frames");
  t->add("sync.min_edges", &y->min_edges, "edges per channel before the box's clock maps anything");
  t->add("sync.max_edges", &y->max_edges, "recent edges per channel in its fit");
  t->add("sync.camera_offset", &y->camera_offset, "the camera channel's counter less the keypoint frame number: auto (the LED code, else host times) or an integer");
  t->add("sync.mocap_offset", &y->mocap_offset, "the mocap channel's counter less the mocap frame number: auto (host times) or an integer");
  t->add("sync.camera_latency_s", &y->camera_latency_s, "a keypoint frame's capture_t_ns after its exposure edge (0: the exposure start)", "s");
  t->add("sync.mocap_latency_s", &y->mocap_latency_s, "a mocap frame's arrival stamp after its sync edge, beyond the latency it reports", "s");
  t->add("sync.led_window_frames", &y->led.window_frames, "recent frames read against the LED code", "video frames");
  t->add("sync.led_min_frames", &y->led.min_frames, "frames before a first LED reading", "video frames");
  t->add("sync.led_min_agreement", &y->led.min_agreement, "share of the frames' LED bits that agree with the reading");
  t->add("sync.led_min_margin", &y->led.min_margin, "... above the share of any other pulse phase");
  t->add("sync.led_min_contrast", &y->led.min_contrast, "the LED's two levels apart by this many spreads within a level");
  t->add("sync.min_votes", &y->vote.min_votes, "frames stamped on the box's host clock before an offset holds");
  t->add("sync.max_votes", &y->vote.max_votes, "recent frames counted");
  t->add("sync.min_share", &y->vote.min_share, "share of the recent frames for the offset held");
  t->add("sync.max_off_edge", &y->vote.max_off_edge, "a stamp further than this from an edge is no vote", "periods");
  bind_offline_options(t, "offline", &o->acquire);
}

}  // namespace mvalign
