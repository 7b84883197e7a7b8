// The offline method's inputs: what it refuses, what every stage reads, and the warp helpers
// the stages share.
#include <algorithm>
#include <cmath>

#include "align/pipeline/offline_stages.hpp"

namespace mvalign {
namespace {

// Head height is measured against the torso and the camera needs spread-out points: the
// shoulders, hips and head must be seen in a good share of the frames.
Status check_keypoint_joints(const KeypointSequence& kp) {
  std::string missing;
  for (Joint j : {Joint::kHead, Joint::kLShoulder, Joint::kRShoulder, Joint::kLHip, Joint::kRHip}) {
    int seen = 0;
    for (int f = 0; f < kp.frame_count(); ++f) seen += kp.keypoints[KeypointSequence::at(f, j)].confidence > 0;
    if (seen < kp.frame_count() / 4) missing += (missing.empty() ? "" : ", ") + std::string(joint_name(j));
  }
  if (missing.empty()) return Status::ok();
  return Status(ErrorCode::kFailedPrecondition,
                "too few joints in the keypoints: " + missing + " detected in under a quarter of the frames (head, shoulders and hips are needed)");
}

Status check_mocap_joints(const MocapSequence& mocap) {
  for (Joint j : {Joint::kNeck, Joint::kHead}) {
    int have = 0;
    for (int f = 0; f < mocap.frame_count; ++f) have += mocap.has(f, j);
    if (have < mocap.frame_count / 2)
      return Status(ErrorCode::kFailedPrecondition, "the mocap has no " + std::string(joint_name(j)) + " in most frames: head height cannot be measured");
  }
  return Status::ok();
}

}  // namespace

Status check_align_input(const AlignInput& in) {
  if (!in.mocap || !in.keypoints) return invalid_argument("align needs both mocap and keypoints");
  if (!(in.video_rate_hz > 0)) return invalid_argument("the video frame rate is unknown: give it (OpenPose JSON does not carry it)");
  if (!(in.mocap->rate_hz > 0) || in.mocap->frame_count < 10) return Status(ErrorCode::kFailedPrecondition, "the mocap sequence is too short");
  if (in.keypoints->frame_count() < 10) return Status(ErrorCode::kFailedPrecondition, "the keypoint sequence has fewer than 10 frames");
  MVALIGN_RETURN_IF_ERROR(check_keypoint_joints(*in.keypoints));
  if (in.intrinsics.width_px <= 0 || in.intrinsics.height_px <= 0)
    return invalid_argument("the image size is unknown: give a camera file or the keypoints' image size");
  MVALIGN_RETURN_IF_ERROR(check_mocap_joints(*in.mocap));
  if (in.known_mocap_time_s && static_cast<int>(in.known_mocap_time_s->size()) != in.keypoints->frame_count())
    return invalid_argument("the known warp needs one mocap time per keypoint row");
  return Status::ok();
}

Result<AlignContext> make_align_context(const AlignInput& in, const OfflineAlignOptions& o) {
  AlignContext c;
  c.options = &o;
  c.progress("cleaning", 0.0);
  c.mocap = fill_mocap_gaps(*in.mocap, static_cast<int>(o.mocap_max_gap_s * in.mocap->rate_hz));
  Result<CleanedKeypoints> cleaned = clean_keypoints(*in.keypoints, o.clean);
  if (!cleaned) return cleaned.status();
  c.cleaned = std::move(*cleaned);
  c.video_rate_hz = in.video_rate_hz;
  c.intrinsics = in.intrinsics;
  c.camera = o.camera;
  if (!(c.intrinsics.fx_px > 0)) {
    // Unknown camera: start from a normal lens (horizontal field of view about 55 degrees).
    c.intrinsics.fx_px = c.intrinsics.fy_px = 0.96 * std::max(c.intrinsics.width_px, c.intrinsics.height_px);
    c.intrinsics.cx_px = c.intrinsics.width_px / 2.0;
    c.intrinsics.cy_px = c.intrinsics.height_px / 2.0;
    c.camera.estimate_focal = true;
    c.focal_guessed = true;
  }
  c.head_height_m = mean_head_height_m(c.mocap);
  c.initial_cam_from_world = in.initial_cam_from_world;
  c.raw = in.keypoints;
  c.known_warp = in.known_mocap_time_s != nullptr;
  return c;
}

double AlignContext::video_time_s(int row) const {
  return static_cast<double>(keypoints().frame_index[static_cast<std::size_t>(row)]) / video_rate_hz;
}

FrameDetections AlignContext::detections(int row) const {
  return usable_detections(keypoints(), row, options->min_detection_confidence, &cleaned.flags);
}

FrameDetections AlignContext::measured(int row) const {
  if (!raw) return detections(row);
  FrameDetections d = usable_detections(*raw, row, options->min_detection_confidence, nullptr);
  for (int j = 0; j < kJointCount; ++j) d.usable[static_cast<std::size_t>(j)] = d.usable[static_cast<std::size_t>(j)] && d.px[static_cast<std::size_t>(j)].allFinite();
  return d;
}

void AlignContext::progress(const std::string& stage, double done) const {
  if (options && options->progress) options->progress(stage, done);
}

Warp linear_warp(const AlignContext& c, double scale, double offset_s) {
  Warp w(static_cast<std::size_t>(c.rows()));
  for (int r = 0; r < c.rows(); ++r) w[static_cast<std::size_t>(r)] = (scale * c.video_time_s(r) + offset_s - c.mocap.start_time_s) * c.mocap.rate_hz;
  return w;
}

Warp known_warp(const AlignContext& c, const std::vector<double>& mocap_time_s) {
  Warp w(mocap_time_s.size());
  for (std::size_t r = 0; r < w.size(); ++r) w[r] = (mocap_time_s[r] - c.mocap.start_time_s) * c.mocap.rate_hz;
  return w;
}

LinearTimeMap fit_time_map(const AlignContext& c, const std::vector<double>& mocap_time_s) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t r = 0; r < mocap_time_s.size(); ++r) {
    const double x = c.video_time_s(static_cast<int>(r)), y = mocap_time_s[r];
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

int frames_outside(const AlignContext& c, const Warp& warp) {
  int n = 0;
  for (double w : warp) n += w < 0 || w > c.mocap.frame_count - 1;
  return n;
}

double start_score(const AlignContext& c, const Warp& warp, double mean_distance_px) {
  const double inside = 1.0 - static_cast<double>(frames_outside(c, warp)) / c.rows();
  return inside * mean_distance_px + (1 - inside) * c.camera.clamp_px;
}

std::vector<Correspondence> camera_correspondences(const AlignContext& c, const Warp& warp, const std::vector<FrameCorrection>* offsets) {
  std::vector<Correspondence> corr;
  const int step = std::max(1, c.rows() / c.options->camera_frames);
  for (int r = 0; r < c.rows(); r += step) {
    const double wf = warp[static_cast<std::size_t>(r)];
    if (wf < 0 || wf > c.mocap.frame_count - 1) continue;  // no mocap at that time
    const Eigen::Vector2d shift = offsets ? (*offsets)[static_cast<std::size_t>(r)].offset_px : Eigen::Vector2d::Zero();
    append_correspondences(c.mocap, wf, c.detections(r), &corr, -1, shift);
  }
  return corr;
}

}  // namespace mvalign
