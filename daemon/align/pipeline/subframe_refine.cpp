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
  // Each row's cost at every shift tried, once (the windows overlap by half): clamped residuals
  // after the frame's median offset; 0 where the shifted time has no mocap.
  const std::vector<double> grid = shift_grid(o.refine_shift_frames);
  std::vector<double> row_cost(static_cast<std::size_t>(rows) * grid.size(), 0.0);
  for (int r = 0; r < rows; ++r)
    for (std::size_t k = 0; k < grid.size(); ++k) {
      const double f = warp[static_cast<std::size_t>(r)] + grid[k] * mocap_per_video;
      if (f >= 0 && f <= c.mocap.frame_count - 1)
        row_cost[static_cast<std::size_t>(r) * grid.size() + k] = frame_fit(detections[static_cast<std::size_t>(r)], project_at(c.mocap, camera, f), c.camera.clamp_px).cost_px;
    }
  std::vector<WindowShift> out;
  for (int start = 0; start < rows; start += window / 2) {
    const int end = std::min(rows, start + window);
    // The warp never goes back: some row of the window is inside unless both ends are out on one side.
    const double first = warp[static_cast<std::size_t>(start)], last = warp[static_cast<std::size_t>(end - 1)];
    if (!(last < 0 || first > c.mocap.frame_count - 1)) {
      std::vector<double> costs(grid.size(), 0.0);
      for (int r = start; r < end; ++r)
        for (std::size_t k = 0; k < grid.size(); ++k) costs[k] += row_cost[static_cast<std::size_t>(r) * grid.size() + k];
      out.push_back({0.5 * (start + end - 1), mocap_per_video * best_shift_of(costs, o.refine_shift_frames)});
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
