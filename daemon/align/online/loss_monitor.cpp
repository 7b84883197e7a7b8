#include "align/online/loss_monitor.hpp"

#include <algorithm>
#include <vector>

#include "align/pipeline/warp_tools.hpp"

namespace mvalign {

void LossMonitor::watch(double residual_px, std::int64_t frame) {
  if (!(residual_px >= 0)) return;
  recent_px_.push_back(residual_px);
  const auto window = static_cast<std::size_t>(5 * options_.video_rate_hz);
  if (recent_px_.size() > window) recent_px_.pop_front();
  if (recent_px_.size() < window) return;
  const double level = median_of(std::vector<double>(recent_px_.begin(), recent_px_.end()));
  if (level_px_ <= 0) {
    level_px_ = level;
    return;
  }
  if (!lost_since_ && level > std::max(options_.lost_ratio * level_px_, options_.lost_floor_px))
    lost_since_ = frame - static_cast<std::int64_t>(recent_px_.size() / 2);  // where the median crossed
}

void LossMonitor::restart() {
  recent_px_.clear();
  lost_since_.reset();
}

void LossMonitor::reset() {
  restart();
  level_px_ = 0;
}

}  // namespace mvalign
