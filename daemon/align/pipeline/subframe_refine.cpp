// Step 7 of the offline method: DTW works on whole video frames, so in windows of
// refine_window_s try small shifts of the mocap time and keep the one that fits best.
#include <algorithm>

#include "align/pipeline/offline_stages.hpp"
#include "align/pipeline/subframe_shift.hpp"

namespace mvalign {

std::vector<WindowShift> window_shifts(const AlignContext& c, const CameraCalibration& camera, const Warp& warp) {
  const OfflineAlignOptions& o = *c.options;
  const int rows = c.rows();
  const double mocap_per_video = c.mocap.rate_hz / c.video_rate_hz;
  const int window = std::max(10, static_cast<int>(o.refine_window_s * c.video_rate_hz));
  std::vector<FrameDetections> detections(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) detections[static_cast<std::size_t>(r)] = c.measured(r);
  // Cost of row r at mocap frame f: clamped residuals after the frame's median offset.
  auto frame_cost = [&](int r, double f) { return frame_fit(detections[static_cast<std::size_t>(r)], project_at(c.mocap, camera, f), c.camera.clamp_px).cost_px; };
  const auto inside = [&](double f) { return f >= 0 && f <= c.mocap.frame_count - 1; };
  std::vector<WindowShift> out;
  for (int start = 0; start < rows; start += window / 2) {
    const int end = std::min(rows, start + window);
    // The warp never goes back: some row of the window is inside unless both ends are out on one side.
    const double first = warp[static_cast<std::size_t>(start)], last = warp[static_cast<std::size_t>(end - 1)];
    if (!(last < 0 || first > c.mocap.frame_count - 1)) {
      const double shift = best_shift([&](double s) {
        double sum = 0;
        for (int r = start; r < end; ++r) {
          const double f = warp[static_cast<std::size_t>(r)] + s * mocap_per_video;
          if (inside(f)) sum += frame_cost(r, f);
        }
        return sum;
      }, o.refine_shift_frames);
      out.push_back({0.5 * (start + end - 1), mocap_per_video * shift});
    }
    if (end == rows) break;
  }
  return out;
}

Warp refine_subframe(const AlignContext& c, const CameraCalibration& camera, Warp warp) {
  const std::vector<WindowShift> shifts = window_shifts(c, camera, warp);
  if (shifts.empty()) return warp;
  for (int r = 0; r < c.rows(); ++r) {
    const auto it = std::upper_bound(shifts.begin(), shifts.end(), static_cast<double>(r), [](double v, const WindowShift& w) { return v < w.centre_row; });
    const std::size_t hi = std::min(static_cast<std::size_t>(it - shifts.begin()), shifts.size() - 1);
    const std::size_t lo = hi > 0 ? hi - 1 : 0;
    const double u = hi == lo ? 0 : std::clamp((r - shifts[lo].centre_row) / (shifts[hi].centre_row - shifts[lo].centre_row), 0.0, 1.0);
    double& f = warp[static_cast<std::size_t>(r)];
    f = std::clamp(f + (1 - u) * shifts[lo].shift_frames + u * shifts[hi].shift_frames, 0.0, c.mocap.frame_count - 1.0);
  }
  return warp;
}

}  // namespace mvalign
