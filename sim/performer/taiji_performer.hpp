// A performer of the Taiji score (taiji_routine.hpp): a body, a style (how large the movements
// are, how much each take varies) and a tempo curve, giving a mocap sequence plus, for every
// phase of the score, when it was performed. Two performances of the same score know which of
// their moments correspond, which is the ground-truth time warp of every pairing.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/sequence.hpp"
#include "core/status.hpp"
#include "sim/performer/body_model.hpp"
#include "sim/performer/taiji_routine.hpp"

namespace mvalign::sim {

struct TaijiOptions {
  BodyShape body;
  double amplitude = 1.0;        // 1 a master; ~0.6 a beginner: shallower stances, lower kicks, shorter steps
  double tempo = 1.0;            // > 1 faster than the nominal score
  double tempo_variation = 0.12; // relative swing of the tempo curve (periods 20-90 s)
  double pose_variation = 0.5;   // take-to-take variation: 1 is about 6 deg of arm, 3 cm of step, 8% of phase time
  double duration_s = 300;       // the score is scaled to last this long at tempo 1 [s]
  // The routine performed this many times in a row, walking back to the start between (a long
  // session at the routine's own pace; the score's phases get keys per repetition).
  int repetitions = 1;
  double lead_in_s = 2, lead_out_s = 2;  // standing still before and after [s]
  double rate_hz = 100;
  Eigen::Vector2d start_m{0, 0}; // where the performer starts, on the floor [m]
  double start_heading_deg = 0;  // 0 faces +y; positive turns left (about +z)
  Mistake mistake = Mistake::kNone;
  int mistake_form = 10;         // cloud hands
  std::uint32_t seed = 1;
  Status check() const;
};

// Keys of a repeated routine: repetition r's phase k has r * kRepetitionKeys + k; the walk back
// after it r * kRepetitionKeys + kWalkKeys + step.
constexpr int kRepetitionKeys = 10000, kWalkKeys = 5000;

struct Performance {
  MocapSequence mocap;           // 0 s at frame 0
  std::vector<Phase> score;      // as performed (with any mistake, and the walks back between repetitions)
  std::vector<double> phase_start_s;  // score.size() + 1 entries: starts, then the end [s]
};

Result<Performance> perform_taiji(const TaijiOptions& options);

// The time in `to` [s] of the moment of the score that `from` performs at `t_from_s`. Phases
// that `to` does not perform (a skipped repetition) map to where it resumes the score; phases only
// `from` performs (an extra repetition) map to where `to` is at their start. Monotonic in t_from_s.
double matching_time(const Performance& from, double t_from_s, const Performance& to);

}  // namespace mvalign::sim
