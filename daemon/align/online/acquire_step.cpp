// Acquisition as a step of the online aligner: the offline method on the first `acquire_s` of
// video (retried while its offset is not confident), or again on the video since a loss. Each
// attempt is scheduled at a fixed frame and built from what had arrived by then, so a worker may
// solve it late without changing what it finds.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "align/online/keypoint_rows.hpp"
#include "align/online/online_aligner.hpp"
#include "align/pipeline/frame_joints.hpp"
#include "align/pipeline/warp_tools.hpp"

namespace mvalign {
namespace {

// Frames [first, first + count) of a mocap sequence, on its clock.
MocapSequence mocap_span(const MocapSequence& m, int first, int count) {
  MocapSequence out;
  out.source = m.source;
  out.rate_hz = m.rate_hz;
  out.start_time_s = m.start_time_s + first / m.rate_hz;
  out.frame_count = count;
  const auto a = static_cast<std::ptrdiff_t>(first) * kJointCount, b = a + static_cast<std::ptrdiff_t>(count) * kJointCount;
  out.joint_in_world_m.assign(m.joint_in_world_m.begin() + a, m.joint_in_world_m.begin() + b);
  out.valid.assign(m.valid.begin() + a, m.valid.begin() + b);
  return out;
}

std::string fit_at(const StartHypothesis& h) {
  char b[96];
  std::snprintf(b, sizeof b, "video on mocap %.1f-%.1f s, fit %.1f px", h.first_mocap_s, h.last_mocap_s, h.final_px);
  return b;
}

// Whether a finalist fits about as well as the winner at another place in the mocap.
bool has_rival(const AlignmentRecord& rec, double fit_ratio, double min_apart_s) {
  if (rec.hypotheses.empty() || !std::isfinite(rec.hypotheses[0].final_px)) return false;
  const StartHypothesis& best = rec.hypotheses[0];
  return std::any_of(rec.hypotheses.begin() + 1, rec.hypotheses.end(), [&](const StartHypothesis& h) {
    return std::isfinite(h.final_px) && h.final_px <= fit_ratio * best.final_px && apart_s(h, best) >= min_apart_s;
  });
}

// What the acquisition weighed: the winner, and each finalist at another place with its fit.
std::string choice_of(const AlignmentRecord& rec, double min_apart_s) {
  if (rec.hypotheses.empty()) return "";
  std::string s = fit_at(rec.hypotheses[0]);
  std::vector<const StartHypothesis*> listed = {&rec.hypotheses[0]};
  for (const StartHypothesis& h : rec.hypotheses) {
    if (!std::isfinite(h.final_px)) continue;
    const bool elsewhere = std::all_of(listed.begin(), listed.end(), [&](const StartHypothesis* l) { return apart_s(h, *l) >= min_apart_s; });
    if (!elsewhere) continue;
    s += (listed.size() == 1 ? " over " : ", ") + fit_at(h);
    listed.push_back(&h);
  }
  return s;
}

// How well a camera and a warp fit a stretch of video: the median over frames of the mean joint
// distance from detection to projection after the frame's median offset, clamped (step 6's
// offset, the camera's robust cost), on the job's detections and clamp [px].
double stretch_fit_px(const AcquireJob& job, const CameraCalibration& cam, const std::vector<double>& mocap_time_s) {
  std::vector<double> per_frame;
  for (int i = 0; i < job.video.frame_count(); ++i) {
    const double t = mocap_time_s[static_cast<std::size_t>(i)];
    if (!std::isfinite(t)) continue;
    const Projected p = project_at(job.mocap, cam, (t - job.mocap.start_time_s) * job.mocap.rate_hz, job.mocap.frame_count);
    const FrameFit fit = frame_fit(usable_detections(job.video, i, job.align.min_detection_confidence), p, job.align.camera.clamp_px);
    if (fit.joints >= 3) per_frame.push_back(fit.cost_px / fit.joints);
  }
  return per_frame.empty() ? 1e9 : median_of(per_frame);
}

// A record's warp per row of the job's video, the record starting at row `record_row`, over rows
// [from, job's end) only (NaN elsewhere) [mocap s].
std::vector<double> warp_over(const AcquireJob& job, const AlignmentRecord& rec, std::size_t record_row, std::size_t from) {
  std::vector<double> out(static_cast<std::size_t>(job.video.frame_count()), NAN);
  for (std::size_t i = std::max(from, record_row); i < out.size(); ++i) out[i] = rec.frames[i - record_row].mocap_time_s;
  return out;
}

// Rows [first_row, end) of the job's video aligned alone (the whole of it from row 0).
Result<AlignmentRecord> align_rows(const AcquireJob& job, int first_row) {
  const int n = job.video.frame_count() - first_row;
  const KeypointSequence video = first_row == 0 ? job.video : rows_of(job.video, first_row, n);
  std::vector<double> known;
  if (!job.known_mocap_time_s.empty()) known.assign(job.known_mocap_time_s.begin() + first_row, job.known_mocap_time_s.end());
  const AlignInput in{&job.mocap, &video, job.video_rate_hz, job.intrinsics, job.start, known.empty() ? nullptr : &known};
  return align_offline(in, job.align);
}

// A second look's two alignments, each with its own camera, on the video since the loss (the
// job's rows from tail_row): whether the tail's own fits them better than the whole span's.
bool tail_fits_better(const AcquireJob& job, const AlignmentRecord& whole, const AlignmentRecord& tail) {
  const auto from = static_cast<std::size_t>(job.tail_row);
  return stretch_fit_px(job, tail.camera.camera, warp_over(job, tail, from, from)) <
         stretch_fit_px(job, whole.camera.camera, warp_over(job, whole, 0, from));
}

// A record of the whole job's video: its fit over the newest `rows` rows, and over all [px].
std::pair<double, double> newest_fit(const AcquireJob& job, const AlignmentRecord& rec, int rows) {
  const auto newest_from = static_cast<std::size_t>(std::max(0, job.video.frame_count() - rows));
  return {stretch_fit_px(job, rec.camera.camera, warp_over(job, rec, 0, newest_from)), stretch_fit_px(job, rec.camera.camera, warp_over(job, rec, 0, 0))};
}

}  // namespace

void OnlineAligner::schedule_acquire() {
  const int rows = video_.frame_count();
  const double seconds = timing_known() ? options_.sync_acquire_s : options_.acquire_s;
  const int first_rows = static_cast<int>(seconds * options_.video_rate_hz);
  if (rows < first_rows || mocap().frame_count < 0.5 * seconds * mocap().rate_hz) return;
  // Retry every `acquire_retry_s` of video, not every frame.
  const int retry = std::max(1, static_cast<int>(options_.acquire_retry_s * options_.video_rate_hz));
  if ((rows - first_rows) % retry != 0) return;
  acquisitions_.push(first_acquire_job(rows >= 3 * first_rows));  // waited long enough: take what it finds
}

AcquireJob OnlineAligner::acquire_job(std::int64_t at, std::int64_t first, KeypointSequence video, MocapSequence mocap,
                                      bool again, bool accept_any, bool first_look) const {
  AcquireJob job;
  job.epoch = epoch_;
  job.at = at;
  job.first = first;
  job.again = again;
  job.first_look = first_look;
  job.accept_any = accept_any;
  job.mocap = std::move(mocap);
  job.video = std::move(video);
  job.video_rate_hz = options_.video_rate_hz;
  job.intrinsics = options_.intrinsics;
  if (camera_.camera()) job.start = camera_.camera()->camera.cam_from_world;
  job.known_mocap_time_s = known_mocap_time_s(first, job.video.frame_count());
  job.align = options_.acquire;
  // Again after a loss the camera is known and windows wait for the answer: the best screened
  // start only (each finalist is a whole alignment; an hour at 20 x fell 6 s behind with two).
  // A second look against a reference, rarer and on its whole performance, weighs them as
  // offline (one finalist put a whole repeated routine's 60 s on the wrong repetition).
  if (again && !spans_loss(first_look)) job.align.max_finalists = 1;
  // The first alignment weighs two places on their final fits (offline_aligner.hpp says why
  // these are not the offline defaults).
  if (!again && options_.acquire_rival_screen_ratio > 0) {
    job.align.rival_screen_ratio = std::max(options_.acquire_rival_screen_ratio, job.align.finalist_ratio);
    job.align.best_peak_at_rate_1 = true;
  }
  // Waited long enough for the video to tell two places apart: the earliest of them.
  if (accept_any && !again) job.align.earliest_within_ratio = std::max(job.align.earliest_within_ratio, options_.ambiguous_fit_ratio);
  job.min_confidence = options_.min_confidence;
  job.min_inliers = options_.min_inliers;
  job.ambiguous_fit_ratio = options_.ambiguous_fit_ratio;
  job.ambiguous_apart_s = options_.ambiguous_apart_s;
  job.newest_fit_ratio = options_.newest_fit_ratio;
  return job;
}

AcquireJob OnlineAligner::first_acquire_job(bool accept_any) const {
  return acquire_job(newest_frame(), ledger_.first(), video_, mocap(), false, accept_any);
}

void OnlineAligner::maybe_reacquire() {
  if (!loss_.lost_since() || windows_.out() || !acquisitions_.empty()) return;
  // At a fixed frame, once the steps before it are done: the same data whatever the timing.
  const std::int64_t at = reacquire_at();
  if (newest_frame() < at || next_step() <= at) return;
  const bool first_look = first_look_due();
  const std::int64_t since = std::max(ledger_.first(), *loss_.lost_since());
  // The first look: the video since the loss and some before it; the second: since the loss,
  // and against a reference the newest span through it too.
  std::int64_t from = since;
  if (first_look) from = since - static_cast<std::int64_t>(options_.reacquire_before_s * options_.video_rate_hz);
  if (spans_loss(first_look)) from = std::min(since, at + 1 - static_cast<std::int64_t>(options_.reacquire_span_s * options_.video_rate_hz));
  const int rows = static_cast<int>(at - std::max(ledger_.first(), from) + 1);
  start_epoch();  // what is in flight belongs to the warp that was lost
  windows_.start_at(at);
  const int first = row_of(at) - rows + 1;
  AcquireJob job = acquire_job(at, ledger_.first() + first, rows_of(video_, first, rows),
                               reacquire_mocap(ledger_.first() + first, at, first_look), true, true, first_look);
  job.lost_since = *loss_.lost_since();
  if (spans_loss(first_look)) job.tail_row = static_cast<int>(since - job.first);
  acquisitions_.push(std::move(job));
}

MocapSequence OnlineAligner::reacquire_mocap(std::int64_t from_frame, std::int64_t at, bool within_reach) const {
  // The mocap that had arrived with frame `at` (not what came in since), and on a first look
  // within reach of where the warp in use put the video: a routine that repeats similar
  // movements fits its other repetitions about as well, and a warp that lost its tempo is
  // seconds off, not minutes.
  double lo_s = INFINITY, hi_s = -INFINITY;
  for (std::int64_t index = from_frame; index <= at; ++index)
    if (ledger_.holds(index) && std::isfinite(ledger_.warp_s(index))) {
      lo_s = std::min(lo_s, ledger_.warp_s(index));
      hi_s = std::max(hi_s, ledger_.warp_s(index));
    }
  const int arrived = arrived_mocap(at);
  int from = 0, to = arrived;
  if (within_reach && std::isfinite(lo_s)) {
    to = std::clamp(static_cast<int>(std::ceil(mocap_frame_of(hi_s + options_.reacquire_reach_s))) + 1, 0, arrived);
    from = std::clamp(static_cast<int>(std::floor(mocap_frame_of(lo_s - options_.reacquire_reach_s))), 0, to);
    // The warp in use nowhere near the mocap held (it ran past the live mocap's end, or before
    // what is kept of it): all of it.
    if (to - from < static_cast<int>(options_.reacquire_reach_s * mocap().rate_hz)) from = 0, to = arrived;
  }
  return mocap_span(mocap(), from, to - from);
}

std::optional<AcquireJob> OnlineAligner::prepare_acquire() {
  return acquisitions_.hand_out();  // a copy: the end of input may have to solve it here
}

AcquireSolution OnlineAligner::solve_acquire(const AcquireJob& job) {
  AcquireSolution out{job.epoch, job.at, std::nullopt};
  Result<AlignmentRecord> rec = align_rows(job, 0);
  // A second look: the video since the loss alone where that fits it better than the span.
  if (job.tail_row > 0 && job.tail_row < job.video.frame_count()) {
    Result<AlignmentRecord> tail = align_rows(job, job.tail_row);
    if (tail && (!rec || tail_fits_better(job, *rec, *tail))) {
      rec = std::move(tail);
      out.first_row = job.tail_row;
    }
  }
  if (!rec) {
    out.choice = "failed: " + rec.status().message();
    return out;
  }
  const std::string seconds = std::to_string(static_cast<int>(rec->frames.size()) / static_cast<int>(std::lround(job.video_rate_hz))) + " s of video: ";
  out.choice = seconds + choice_of(*rec, job.ambiguous_apart_s);
  // Two places that fit about as well: wait for the video that tells them apart.
  if (!job.accept_any && has_rival(*rec, job.ambiguous_fit_ratio, job.ambiguous_apart_s)) {
    out.choice = seconds + "ambiguous, waiting for more video: " + choice_of(*rec, job.ambiguous_apart_s);
    return out;
  }
  char why[160];
  // A head-height offset of low confidence may be a wrong peak: wait for more video.
  if (!job.accept_any && rec->global.confidence < job.min_confidence && rec->start.rfind("head-height", 0) == 0) {
    std::snprintf(why, sizeof why, "; waiting for more video: head-height confidence %.2f < alignment.min_confidence %.2f", rec->global.confidence,
                  job.min_confidence);
    out.choice += why;
    return out;
  }
  // A camera that fits few joints: the warp is wrong somewhere (too little video to tell).
  if (!job.accept_any && rec->camera.inlier_fraction < job.min_inliers) {
    std::snprintf(why, sizeof why, "; waiting for more video: the camera fits %.0f%% of the joints < alignment.min_inliers %.0f%%",
                  100 * rec->camera.inlier_fraction, 100 * job.min_inliers);
    out.choice += why;
    return out;
  }
  // Its newest seconds fit far worse than the rest: the open end of the warp (where tracking
  // goes on from) stalled or ran ahead, as the video it has is not enough to place them.
  if (!job.accept_any) {
    const auto [newest_px, all_px] = newest_fit(job, *rec, static_cast<int>(std::lround(5 * job.video_rate_hz)));
    if (newest_px > job.newest_fit_ratio * all_px) {
      std::snprintf(why, sizeof why, "; waiting for more video: its newest 5 s fit %.1f px against %.1f px over all", newest_px, all_px);
      out.choice += why;
      return out;
    }
  }
  out.record = std::move(*rec);
  return out;
}

std::vector<AlignmentResult> OnlineAligner::apply_acquire(AcquireSolution solution) {
  std::optional<AcquireJob> taken = acquisitions_.take(solution, epoch_);
  if (!taken) return {};  // stale
  AcquireJob job = std::move(*taken);
  if (solution.first_row > 0) {  // the record holds the job's video from that row on
    job.first += solution.first_row;
    job.video = rows_of(job.video, solution.first_row, job.video.frame_count() - solution.first_row);
    if (!job.known_mocap_time_s.empty()) job.known_mocap_time_s.erase(job.known_mocap_time_s.begin(), job.known_mocap_time_s.begin() + solution.first_row);
  }
  acquisition_choice_ = (job.again ? "reacquisition, " : "first alignment, ") + solution.choice;
  if (!job.again && !solution.record) return {};  // still acquiring: the next attempt will tell
  const bool replaced = solution.record && install_acquisition(job, std::move(*solution.record));
  std::vector<AlignmentResult> out = commit_burst(job.at - commit_lag(), job.at);
  // A first look that kept the warp in use: the loss stands, for the second look.
  second_look_ = job.again && job.first_look && !replaced;
  if (second_look_) loss_.mark_lost(job.lost_since);
  return out;
}

bool OnlineAligner::keeps_warp(const AcquireJob& job, const AlignmentRecord& rec) const {
  // Both over the frames since the loss that the warp in use has reached (before it, the two
  // agree: the new alignment sees them only to start from where the warp was right).
  const auto rows = static_cast<std::size_t>(job.video.frame_count());
  std::vector<double> current(rows, NAN), found(rows, NAN), gaps_s;
  for (std::size_t i = 0; i < rows; ++i) {
    const std::int64_t index = job.first + static_cast<std::int64_t>(i);
    if (index < std::max(ledger_.current_from(), job.lost_since) || !ledger_.holds(index)) continue;
    current[i] = ledger_.warp_s(index);
    if (!std::isfinite(current[i])) continue;
    found[i] = rec.frames[i].mocap_time_s;
    if (index < ledger_.committed_until()) gaps_s.push_back(std::abs(found[i] - current[i]));
  }
  if (!gaps_s.empty() && median_of(gaps_s) <= options_.reacquire_agree_s) return true;  // the same warp
  // Another warp: taken only if it fits the video clearly better (an alignment of 20 s of
  // another performer can itself go wrong: one put the warp 3 s ahead).
  return stretch_fit_px(job, rec.camera.camera, found) > options_.reacquire_better * stretch_fit_px(job, camera_.camera()->camera, current);
}

bool OnlineAligner::install_acquisition(const AcquireJob& job, AlignmentRecord rec) {
  if (job.again && keeps_warp(job, rec)) {
    // The residuals rose for another reason (another performer's pose, a stretch the mocap does
    // not match): the warp stands, and the level they are watched against is the one from now.
    if (!job.first_look) {
      ++confirmed_losses_;
      loss_.relevel();
    }
    return false;
  }
  lock_.clear();  // a new warp: its line, if any, is for the windows to find
  if (job.again) {
    ++reacquisitions_;
    ledger_.start_warp_at_next_commit();
  } else {
    start_epoch();  // later attempts still queued are not needed
    confidence_ = rec.global.confidence;
    options_.intrinsics = rec.camera.camera.intrinsics;  // with the focal length if it was estimated
    windows_.start_at(job.at);
    state_ = OnlineState::kTracking;
  }
  camera_.install(rec.camera, job.again ? std::nullopt : std::optional<std::int64_t>(job.at));
  // The acquisition's warp is the lock's first evidence: if it is a line, frames go out on it.
  if (lock_applies()) {
    for (int i = 0; i < job.video.frame_count(); ++i) lock_.add_evidence(job.first + i, rec.frames[static_cast<std::size_t>(i)].mocap_time_s);
    lock_.refit();
  }
  // Committed frames are final; the others take the new warp.
  for (int i = 0; i < job.video.frame_count(); ++i) {
    const std::int64_t index = job.first + i;
    if (index < std::max(ledger_.committed_until(), ledger_.first()) || !ledger_.holds(index)) continue;
    ledger_.set_warp_s(index, lock_.locked() ? lock_.at(index) : rec.frames[static_cast<std::size_t>(i)].mocap_time_s);
  }
  cleaned_ = std::move(rec.cleaned);
  cleaned_first_ = job.first;
  return true;
}

std::vector<AlignmentResult> OnlineAligner::run_acquisitions_inline() {
  std::vector<AlignmentResult> out;
  while (!acquisitions_.empty() && !acquisitions_.handed()) append(&out, apply_acquire(solve_acquire(acquisitions_.front())));
  return out;
}

bool OnlineAligner::acquire_now() {
  const AcquireJob job = first_acquire_job(true);
  AcquireSolution s = solve_acquire(job);
  acquisition_choice_ = "at the end of input, first alignment, " + s.choice;
  if (!s.record) return false;
  install_acquisition(job, std::move(*s.record));
  return true;
}

}  // namespace mvalign
