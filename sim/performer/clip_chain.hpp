// Performances from recorded mocap: one file as it is, or a routine chained from clips (the
// Bandai motions in ../shared/data, one style per performer). Each clip is moved on the floor so
// that its pelvis starts where the last one ended, and the join is cross-faded over `blend_s`,
// so that no joint jumps. Each clip is one phase of the performance (key = its place in the
// list), so two chains of the same clips in other styles know their corresponding moments
// (matching_time), clip by clip, as two Taiji takes do phase by phase.
#pragma once

#include <vector>

#include "core/sequence.hpp"
#include "core/status.hpp"
#include "sim/performer/taiji_performer.hpp"

namespace mvalign::sim {

Result<Performance> chain_clips(const std::vector<MocapSequence>& clips, double blend_s = 0.3);

}  // namespace mvalign::sim
