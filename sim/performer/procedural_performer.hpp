// A procedural performer: slow, continuous, aperiodic whole-body motion in the spirit of Taiji
// (weight shifts, sinking, turning, stepping about the floor, arms rising and circling, the odd
// knee lift), on a skeleton with human proportions. Every degree of freedom is a seeded smooth
// random process, so no two stretches of the routine look alike: what temporal alignment needs.
// The full 24-form routine and its pairings grow from this in the simulator issue.
#pragma once

#include <cstdint>

#include "core/sequence.hpp"
#include "core/status.hpp"
#include "sim/performer/body_model.hpp"

namespace mvalign::sim {

struct PerformerOptions {
  double duration_s = 60;
  double rate_hz = 100;
  double stature_m = 1.70;        // scales every segment
  double amplitude = 1.0;         // 1 a master; ~0.6 a beginner (lower lifts, shallower sinks)
  double tempo = 1.0;             // > 1: the same kind of motion, faster
  double floor_range_m = 1.2;     // the pelvis wanders within +- this on the floor
  std::uint32_t seed = 1;
  Status check() const;
};

// Canonical joints [m], Z up, facing about +y at the start; frame 0 at time 0.
Result<MocapSequence> synthesize_performance(const PerformerOptions& options);

}  // namespace mvalign::sim
