// Whether an alignment can be believed, part by part. A mocap and a video of different routines
// still give a camera, a warp and per-frame offsets: the method always returns its best fit.
// What tells a real alignment from such a fit:
//   joints  the detections lie near the aligned mocap joints for the body's size in the image;
//   time    the warp matters: the same camera with the mocap moved elsewhere in time fits much
//           worse (for a mismatch any moment fits about as badly);
//   camera  the pose search's correspondences are mostly inliers.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "align/pipeline/offline_stages.hpp"

namespace mvalign {
namespace {

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// Each usable joint's distance from its corrected projection over the extent of the frame's
// detections (the larger side of their bounding box): the residual in body sizes.
double median_relative_residual(const FramePairing& p) {
  std::vector<double> shares;
  for (std::size_t r = 0; r < p.pairs.size(); ++r) {
    const FramePairs& f = p.pairs[r];
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
    int n = 0;
    for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k)
      if (f.usable[k]) lo = lo.cwiseMin(f.detected_px[k]), hi = hi.cwiseMax(f.detected_px[k]), ++n;
    const double size = n >= 3 ? (hi - lo).maxCoeff() : 0;
    if (!(size > 1)) continue;
    for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k)
      if (f.usable[k]) shares.push_back((f.detected_px[k] - p.corrections[r].apply(f.projected_px[k])).norm() / size);
  }
  return shares.empty() ? 1.0 : median_of(std::move(shares));
}

}  // namespace

Credibility assess_credibility(const AlignContext& c, const CameraPoseEstimate& camera, const Warp& warp, const FramePairing& pairing) {
  const OfflineAlignOptions& o = *c.options;
  Credibility out;
  out.residual_share = median_relative_residual(pairing);
  out.camera_inliers = camera.inlier_fraction;
  // The mocap moved by a quarter, a half and three quarters of its length (round its end).
  const double fit = corrected_distance(pairing, c.camera.clamp_px);
  std::vector<double> elsewhere;
  const double n = c.mocap.frame_count - 1;
  for (double share : {0.25, 0.5, 0.75}) {
    Warp moved = warp;
    for (double& f : moved)
      if (f >= 0 && f <= n) f = std::fmod(f + share * n, n);
    elsewhere.push_back(corrected_distance(pair_frames(c, camera.camera, moved), c.camera.clamp_px));
  }
  const double other = median_of(elsewhere);
  out.time_contrast = other > 0 ? fit / other : 1.0;
  out.parts.push_back({"joints", out.residual_share <= o.credible_max_residual_share,
                       "median residual " + fmt("%.1f%%", 100 * out.residual_share) + " of the body's size in the image (credible: <= " +
                           fmt("%.0f%%", 100 * o.credible_max_residual_share) + ")"});
  out.parts.push_back({"time", out.time_contrast <= o.credible_max_time_contrast,
                       "the mocap elsewhere in time fits " + fmt("%.2f", other) + " px against " + fmt("%.2f", fit) + " px here (ratio " +
                           fmt("%.2f", out.time_contrast) + ", credible: <= " + fmt("%.2f", o.credible_max_time_contrast) + ")"});
  out.parts.push_back({"camera", out.camera_inliers >= o.credible_min_camera_inliers,
                       fmt("%.0f%%", 100 * out.camera_inliers) + " of the pose's correspondences within " + fmt("%.0f", c.camera.clamp_px / 4) +
                           " px (credible: >= " + fmt("%.0f%%", 100 * o.credible_min_camera_inliers) + ")"});
  out.credible = std::all_of(out.parts.begin(), out.parts.end(), [](const CredibilityPart& p) { return p.ok; });
  return out;
}

}  // namespace mvalign
