// Sub-frame refinement of a warp (step 7 of the offline method): DTW pairs whole frames, so over a
// stretch of frames try small shifts of the warp and keep the one the joints fit best. Used on
// the whole recording offline and on every sliding window live.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <optional>
#include <vector>

#include "core/joints.hpp"

namespace mvalign {

// A frame's offset (step 6): the median of its usable joints' detection minus projection [px];
// none with fewer than 3 usable joints.
std::optional<Eigen::Vector2d> median_offset(const std::array<Eigen::Vector2d, kJointCount>& detected_px,
                                             const std::array<Eigen::Vector2d, kJointCount>& projected_px,
                                             const std::array<bool, kJointCount>& usable);
// How well one frame fits: each usable joint's detection against its projection after the
// frame's median offset (step 6), clamped to clamp_px, summed [px]; 0 with fewer than 3 usable
// joints (no offset to fit).
double offset_fit_cost(const std::array<Eigen::Vector2d, kJointCount>& detected_px,
                                       const std::array<Eigen::Vector2d, kJointCount>& projected_px,
                                       const std::array<bool, kJointCount>& usable, double clamp_px);

// The shift in [-max_shift, max_shift] that minimises cost(shift), tried at `steps` points each
// side and refined by a parabola through the best and its neighbours; 0 where no shift gains
// more than 0.3 % (motion too slow to tell).
double best_shift(const std::function<double(double)>& cost, double max_shift, int steps = 8);
// The same in two parts, for costs that are sums over rows each tried once at every shift: the
// shifts tried, and the choice from the costs at them.
std::vector<double> shift_grid(double max_shift, int steps = 8);
double best_shift_of(const std::vector<double>& costs_on_grid, double max_shift);

}  // namespace mvalign
