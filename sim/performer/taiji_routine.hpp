// The movement score of a 24-form (Yang style) Taiji routine: forms made of phases, each phase a
// target the body moves to (a weight shift, a step of one foot, a turn, arm positions, sinking).
// Steps always leave the weight on the other foot first, so one foot is on the ground throughout.
// A performer (taiji_performer.hpp) turns the score into motion with its own body, tempo and style.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "sim/performer/body_model.hpp"

namespace mvalign::sim {

struct Phase {
  int form = 0;                    // 1..24 in the canonical order
  int repetition = 0;              // 0.. within a repeated form (cloud hands 0, 1, 2)
  int key = -1;                    // index in the canonical score; -1: not in it (a mistake's extra copy)
  double seconds = 2;              // nominal duration at tempo 1 [s]
  // Targets at the end of the phase; empty: unchanged.
  int step_foot = -1;              // 0 left, 1 right: this foot moves to `step_m` from the other foot
  Eigen::Vector2d step_m{0, 0};    // (forward, right) in the new facing, for a 1.70 m performer [m]
  double step_lift_m = 0.07;       // height of the foot's arc [m]
  std::optional<double> face_deg;  // heading relative to the routine's start, positive to the left
  std::optional<double> weight, sink, waist_deg, lean_deg, head_deg;
  std::array<std::optional<double>, 2> hold_lift_m;  // foot held off the floor at the end (kicks, rooster)
  std::array<std::optional<ArmPose>, 2> arm;
};

struct FormInfo {
  int number;                      // 1..24
  const char* name;
};
const std::vector<FormInfo>& taiji24_forms();

// The whole routine, about 320 s at tempo 1; phases carry their canonical keys.
std::vector<Phase> taiji24_score();

// A performer's mistake (paper Fig. 6: four "cloud hands" instead of three).
enum class Mistake { kNone, kRepeat, kSkip };
// The score with the last repetition of `form` performed twice (kRepeat; the extra copy has key -1)
// or left out (kSkip). Forms performed once can be repeated but not skipped.
std::vector<Phase> with_mistake(std::vector<Phase> score, Mistake mistake, int form);

}  // namespace mvalign::sim
