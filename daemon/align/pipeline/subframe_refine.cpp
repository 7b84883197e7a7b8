// Step 7 of the offline method: DTW works on whole video frames, so in windows of
// refine_window_s try small shifts of the mocap time and keep the one that fits best.
#include <algorithm>

#include "align/pipeline/offline_stages.hpp"
#include "align/pipeline/subframe_shift.hpp"

namespace mvalign {

Warp refine_subframe(const AlignContext& c, const CameraCalibration& camera, Warp warp) {
  const OfflineAlignOptions& o = *c.options;
  const int rows = c.rows();
  const double mocap_per_video = c.mocap.rate_hz / c.video_rate_hz;
  const int window = std::max(10, static_cast<int>(o.refine_window_s * c.video_rate_hz));
  std::vector<FrameDetections> detections(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) detections[static_cast<std::size_t>(r)] = c.detections(r);
  // Cost of row r at mocap frame f: clamped residuals after the frame's median offset.
  auto frame_cost = [&](int r, double f) { return frame_fit(detections[static_cast<std::size_t>(r)], project_at(c.mocap, camera, f), c.camera.clamp_px).cost_px; };
  std::vector<double> centre, shift;
  for (int start = 0; start < rows; start += window / 2) {
    const int end = std::min(rows, start + window);
    shift.push_back(mocap_per_video * best_shift([&](double s) {
      double sum = 0;
      for (int r = start; r < end; ++r) {
        const double f = warp[static_cast<std::size_t>(r)] + s * mocap_per_video;
        if (f >= 0 && f <= c.mocap.frame_count - 1) sum += frame_cost(r, f);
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
    double& f = warp[static_cast<std::size_t>(r)];
    f = std::clamp(f + (1 - u) * shift[lo] + u * shift[hi], 0.0, c.mocap.frame_count - 1.0);
  }
  return warp;
}

}  // namespace mvalign
