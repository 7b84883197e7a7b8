#include "sim/performer/taiji_routine.hpp"

#include <algorithm>

namespace mvalign::sim {
namespace {

// Arm positions of the routine (flexion, abduction, elbow bend [deg], forearm reach).
constexpr ArmPose kDown{5, 8, 15, 0};
constexpr ArmPose kRaised{85, 8, 10, 0};        // both arms up to shoulder height (commencing)
constexpr ArmPose kPressed{30, 12, 80, -0.4};   // palms pressed down in front of the hips
constexpr ArmPose kBallTop{80, -25, 85, 0};     // forearm across the chest, palm down
constexpr ArmPose kBallBottom{25, -15, 75, -0.3};
constexpr ArmPose kSplitUp{65, 25, 25, 0.3};    // wild horse: the front arm rises diagonally
constexpr ArmPose kPressHip{15, 20, 50, -0.6};  // palm pressing down beside the hip
constexpr ArmPose kRaiseHigh{150, 25, 50, 0.8}; // white crane
constexpr ArmPose kPush{75, -5, 25, 0};
constexpr ArmPose kAcross{40, -20, 60, 0};
constexpr ArmPose kBrush{20, 25, 40, -0.5};     // sweeping past the knee
constexpr ArmPose kDrawBack{60, 30, 100, 0.6};  // hand drawn back beside the ear
constexpr ArmPose kExtended{60, 0, 30, 0};
constexpr ArmPose kLuteFront{60, -5, 45, 0.5}, kLuteBack{45, -25, 80, 0.3};
constexpr ArmPose kWardOff{75, -30, 90, 0};
constexpr ArmPose kRollBackFront{40, -20, 70, -0.2}, kRollBackRear{35, 20, 60, -0.2};
constexpr ArmPose kPressFront{75, -30, 90, 0}, kPressRear{70, -40, 110, 0};
constexpr ArmPose kWithdraw{60, -5, 100, 0.4};
constexpr ArmPose kHook{85, 60, 20, -0.2};      // single whip's hook hand, out to the side
constexpr ArmPose kSweep{80, -30, 80, 0.3};
constexpr ArmPose kCloudHigh{85, -35, 80, 0.3}, kCloudLow{25, -20, 60, -0.3};
constexpr ArmPose kHighPat{95, 0, 30, 0.3}, kPalmUp{30, -20, 80, 0};
constexpr ArmPose kCrossed{70, -35, 70, 0.6};
constexpr ArmPose kSeparated{95, 70, 20, 0.3};  // arms spread for the heel kicks
constexpr ArmPose kFist{85, 35, 70, 0.2};       // strike the ears with both fists
constexpr ArmPose kCreep{30, 5, 10, -0.2};      // snake creeps down: the arm along the leg
constexpr ArmPose kRooster{110, 10, 90, 1.0};   // golden rooster: elbow over the raised knee
constexpr ArmPose kShuttleUp{130, 15, 80, 1.0}; // fair lady: the arm warding off above the head
constexpr ArmPose kNeedle{45, 0, 10, -0.5};
constexpr ArmPose kFlashUp{140, 40, 70, 0.8};
constexpr ArmPose kFistBelly{40, -30, 90, -0.3}, kPunch{75, -5, 5, 0}, kParry{60, -20, 60, 0.4};
constexpr ArmPose kOpenHigh{120, 40, 30, 0.5};

// Weight value for `share` of the weight on `foot` (0 left, 1 right).
double on(int foot, double share) { return foot == 1 ? share : 1 - share; }
// Sideways sign of the foot `foot` relative to the other: left is to the left (negative right).
double side_of(int foot) { return foot == 0 ? -1 : 1; }

class Score {
 public:
  void form(int number, int repetition = 0) {
    form_ = number;
    repetition_ = repetition;
  }
  Phase& add(double seconds) {
    Phase p;
    p.form = form_;
    p.repetition = repetition_;
    p.seconds = seconds;
    phases_.push_back(p);
    return phases_.back();
  }
  // Weight fully onto the stance foot, then the free foot moves (always in two phases).
  Phase& step(int foot, double forward, double right, double seconds, double shift_seconds = 1.5) {
    add(shift_seconds).weight = on(1 - foot, 0.95);
    Phase& p = add(seconds);
    p.step_foot = foot;
    p.step_m = {forward, right};
    return p;
  }
  void arms(Phase& p, int foot, ArmPose same_side, ArmPose other_side) {
    p.arm[static_cast<std::size_t>(foot)] = same_side;
    p.arm[static_cast<std::size_t>(1 - foot)] = other_side;
  }
  void both_arms(Phase& p, ArmPose a) { p.arm = {a, a}; }
  std::vector<Phase> take() { return std::move(phases_); }

 private:
  std::vector<Phase> phases_;
  int form_ = 0, repetition_ = 0;
};

// Repeated stepping forms: hold the ball on the stance side, step `lead` forward, then split.
void bow_step(Score& s, int lead, double face_deg, ArmPose lead_arm, ArmPose rear_arm, ArmPose lead_ready, ArmPose rear_ready) {
  const int rear = 1 - lead;
  Phase& sit = s.add(1.5);
  sit.weight = on(lead, 0.55);  // sit back before turning out
  sit.face_deg = face_deg + side_of(rear) * -20;
  Phase& gather = s.add(2);
  gather.weight = on(rear, 0.95);
  s.arms(gather, lead, lead_ready, rear_ready);
  gather.waist_deg = side_of(rear) * -15;
  Phase& step = s.add(3);
  step.step_foot = lead;
  step.step_m = {0.45, side_of(lead) * 0.2};
  step.face_deg = face_deg;
  Phase& split = s.add(3);
  split.weight = on(lead, 0.7);
  split.sink = 0.5;
  split.waist_deg = 0;
  s.arms(split, lead, lead_arm, rear_arm);
}

void grasp_birds_tail(Score& s, int lead, double face_deg) {
  const int rear = 1 - lead;
  Phase& ward = s.add(2.5);
  ward.weight = on(lead, 0.7);
  s.arms(ward, lead, kWardOff, kPressHip);
  Phase& roll = s.add(3);
  roll.weight = on(rear, 0.65);
  roll.waist_deg = side_of(rear) * -30;
  s.arms(roll, lead, kRollBackFront, kRollBackRear);
  Phase& press = s.add(2.5);
  press.weight = on(lead, 0.7);
  press.waist_deg = 0;
  press.face_deg = face_deg;
  s.arms(press, lead, kPressFront, kPressRear);
  Phase& withdraw = s.add(2);
  withdraw.weight = on(rear, 0.7);
  s.both_arms(withdraw, kWithdraw);
  Phase& push = s.add(2.5);
  push.weight = on(lead, 0.7);
  s.both_arms(push, kPush);
}

void single_whip(Score& s) {
  Phase& sweep = s.add(2.5);
  sweep.weight = on(0, 0.7);
  sweep.face_deg = 0;
  s.arms(sweep, 0, kSweep, kCloudLow);
  Phase& hook = s.add(2);
  hook.weight = on(1, 0.95);
  hook.face_deg = 20;
  s.arms(hook, 1, kHook, kAcross);
  Phase& step = s.add(3);
  step.step_foot = 0;
  step.step_m = {0.45, -0.3};
  step.face_deg = 90;
  Phase& push = s.add(2.5);
  push.weight = on(0, 0.7);
  push.sink = 0.5;
  s.arms(push, 0, kPush, kHook);
}

void heel_kick(Score& s, int kicking, double face_deg) {
  Phase& cross = s.add(2);
  cross.weight = on(1 - kicking, 0.95);
  cross.face_deg = face_deg;
  s.both_arms(cross, kCrossed);
  cross.sink = 0.2;
  Phase& knee = s.add(2.5);
  knee.hold_lift_m[static_cast<std::size_t>(kicking)] = 0.3;
  Phase& kick = s.add(2);
  kick.step_foot = kicking;
  kick.step_m = {0.5, side_of(kicking) * 0.2};
  kick.step_lift_m = 0;
  kick.hold_lift_m[static_cast<std::size_t>(kicking)] = 0.5;
  s.both_arms(kick, kSeparated);
  Phase& back = s.add(2);
  back.step_foot = kicking;
  back.step_m = {0.12, side_of(kicking) * 0.18};
  back.step_lift_m = 0;
  back.hold_lift_m[static_cast<std::size_t>(kicking)] = 0.3;
}

// Snake creeps down on the `stance` leg with the other leg out, then rises onto that other leg
// and lifts the stance knee (golden rooster).
void snake_and_rooster(Score& s, int stance, double face_deg) {
  const int extended = 1 - stance;
  Phase& down = s.add(2.5);
  down.step_foot = extended;
  down.step_m = {0.15, side_of(extended) * 0.75};
  down.step_lift_m = 0;
  down.hold_lift_m[static_cast<std::size_t>(extended)] = 0;
  down.face_deg = face_deg;
  s.arms(down, stance, kHook, kSweep);
  Phase& creep = s.add(3.5);
  creep.weight = on(stance, 0.85);
  creep.sink = 1.1;
  creep.lean_deg = 25;
  s.arms(creep, stance, kHook, kCreep);
  Phase& rise = s.add(3);
  rise.weight = on(extended, 0.7);
  rise.sink = 0.5;
  rise.lean_deg = 0;
  rise.face_deg = face_deg + side_of(extended) * -60;
  Phase& shift = s.add(1.5);
  shift.weight = on(extended, 0.95);
  Phase& rooster = s.add(3);
  rooster.step_foot = stance;
  rooster.step_m = {0.15, side_of(stance) * 0.15};
  rooster.step_lift_m = 0;
  rooster.hold_lift_m[static_cast<std::size_t>(stance)] = 0.42;
  rooster.sink = 0.2;
  s.arms(rooster, stance, kRooster, kPressHip);
}

}  // namespace

const std::vector<FormInfo>& taiji24_forms() {
  static const std::vector<FormInfo> forms = {
      {1, "commencing"}, {2, "part the wild horse's mane"}, {3, "white crane spreads its wings"},
      {4, "brush knee and twist step"}, {5, "playing the lute"}, {6, "repulse the monkey"},
      {7, "grasp the bird's tail, left"}, {8, "grasp the bird's tail, right"}, {9, "single whip"},
      {10, "cloud hands"}, {11, "single whip"}, {12, "high pat on horse"}, {13, "kick with the right heel"},
      {14, "strike the ears with both fists"}, {15, "turn and kick with the left heel"},
      {16, "snake creeps down, golden rooster on the left leg"},
      {17, "snake creeps down, golden rooster on the right leg"}, {18, "fair lady works at the shuttles"},
      {19, "needle at the sea bottom"}, {20, "flash the arm"}, {21, "turn, deflect, parry and punch"},
      {22, "apparent close up"}, {23, "cross hands"}, {24, "closing"},
  };
  return forms;
}

std::vector<Phase> taiji24_score() {
  Score s;
  s.form(1);
  s.step(0, 0, -0.34, 2.5, 2.5);
  s.add(2).weight = 0.5;
  s.both_arms(s.add(3.5), kRaised);
  Phase& settle = s.add(3.5);
  settle.sink = 0.35;
  s.both_arms(settle, kPressed);

  for (int k = 0; k < 3; ++k) {
    s.form(2, k);
    const int lead = k % 2 == 0 ? 0 : 1;
    bow_step(s, lead, 90, kSplitUp, kPressHip, kBallBottom, kBallTop);
  }
  s.form(3);
  Phase& crane_follow = s.step(1, -0.3, 0.22, 2);
  crane_follow.sink = 0.3;
  s.add(2).weight = on(1, 0.9);
  Phase& crane = s.add(2.5);
  crane.step_foot = 0;
  crane.step_m = {0.25, -0.2};
  s.arms(crane, 1, kRaiseHigh, kPressHip);

  for (int k = 0; k < 3; ++k) {
    s.form(4, k);
    const int lead = k % 2 == 0 ? 0 : 1;
    bow_step(s, lead, 90, kBrush, kPush, kAcross, kDrawBack);
  }
  s.form(5);
  s.step(1, -0.25, 0.2, 2);
  s.add(2).weight = on(1, 0.9);
  Phase& lute = s.add(2.5);
  lute.step_foot = 0;
  lute.step_m = {0.3, -0.2};
  s.arms(lute, 0, kLuteFront, kLuteBack);

  for (int k = 0; k < 4; ++k) {
    s.form(6, k);
    const int back = k % 2 == 0 ? 0 : 1, stay = 1 - back;
    Phase& ready = s.add(2);
    ready.weight = on(stay, 0.95);
    s.arms(ready, stay, kDrawBack, kExtended);
    Phase& retreat = s.add(3);
    retreat.step_foot = back;
    retreat.step_m = {-0.4, side_of(back) * 0.22};
    Phase& push = s.add(2);
    push.weight = on(back, 0.7);
    s.arms(push, stay, kPush, kPressHip);
  }
  s.form(7);
  Phase& ball_l = s.add(2.5);
  ball_l.weight = on(1, 0.95);
  ball_l.face_deg = 45;
  s.arms(ball_l, 1, kBallTop, kBallBottom);
  Phase& step_l = s.add(3);
  step_l.step_foot = 0;
  step_l.step_m = {0.45, -0.22};
  step_l.face_deg = 90;
  grasp_birds_tail(s, 0, 90);

  s.form(8);
  Phase& turn_r = s.add(2.5);
  turn_r.weight = on(1, 0.7);
  turn_r.face_deg = 0;
  Phase& ball_r = s.add(2);
  ball_r.weight = on(0, 0.95);
  ball_r.face_deg = -45;
  s.arms(ball_r, 0, kBallTop, kBallBottom);
  Phase& step_r = s.add(3);
  step_r.step_foot = 1;
  step_r.step_m = {0.45, 0.22};
  step_r.face_deg = -90;
  grasp_birds_tail(s, 1, -90);

  s.form(9);
  single_whip(s);
  for (int k = 0; k < 3; ++k) {
    s.form(10, k);
    Phase& right = s.add(2.5);
    right.weight = on(1, 0.95);
    right.face_deg = 0;
    right.waist_deg = -35;
    right.head_deg = -15;
    s.arms(right, 1, kCloudHigh, kCloudLow);
    Phase& out = s.add(2);
    out.step_foot = 0;
    out.step_m = {0, -0.45};
    Phase& left = s.add(2.5);
    left.weight = on(0, 0.95);
    left.waist_deg = 35;
    left.head_deg = 15;
    s.arms(left, 0, kCloudHigh, kCloudLow);
    Phase& in = s.add(2);
    in.step_foot = 1;
    in.step_m = {0, 0.22};
  }
  s.form(11);
  single_whip(s);
  s.form(12);
  s.step(1, -0.2, 0.2, 2);
  Phase& pat = s.add(2);
  pat.weight = on(1, 0.9);
  pat.sink = 0.2;
  s.arms(pat, 1, kHighPat, kPalmUp);
  Phase& touch = s.add(1.5);
  touch.step_foot = 0;
  touch.step_m = {0.25, -0.2};
  s.form(13);
  heel_kick(s, 1, 60);
  s.form(14);
  Phase& land = s.add(2);
  land.step_foot = 1;
  land.step_m = {0.45, 0.22};
  land.hold_lift_m[1] = 0;
  Phase& strike = s.add(2.5);
  strike.weight = on(1, 0.7);
  strike.sink = 0.5;
  s.both_arms(strike, kFist);
  s.form(15);
  Phase& turn = s.add(2.5);
  turn.weight = on(0, 0.9);
  turn.face_deg = -30;
  heel_kick(s, 0, -60);
  s.form(16);
  snake_and_rooster(s, 1, -30);
  s.form(17);
  snake_and_rooster(s, 0, 30);
  for (int k = 0; k < 2; ++k) {
    s.form(18, k);
    const int lead = k == 0 ? 0 : 1;  // the raised left foot comes down first
    Phase& ready = s.add(2);
    ready.weight = on(1 - lead, 0.95);
    ready.hold_lift_m = {0.0, 0.0};
    s.arms(ready, lead, kBallBottom, kBallTop);
    Phase& step = s.add(3);
    step.step_foot = lead;
    step.step_m = {0.45, side_of(lead) * 0.22};
    step.face_deg = k == 0 ? 45 : -45;
    Phase& ward = s.add(3);
    ward.weight = on(lead, 0.7);
    s.arms(ward, lead, kShuttleUp, kPush);
  }
  s.form(19);
  s.step(1, -0.25, 0.2, 2);
  Phase& needle = s.add(2.5);
  needle.weight = on(1, 0.9);
  needle.lean_deg = 30;
  needle.face_deg = 0;
  s.arms(needle, 1, kNeedle, kPressHip);
  s.form(20);
  Phase& flash_step = s.add(2.5);
  flash_step.step_foot = 0;
  flash_step.step_m = {0.45, -0.22};
  flash_step.lean_deg = 0;
  Phase& flash = s.add(2.5);
  flash.weight = on(0, 0.7);
  s.arms(flash, 1, kFlashUp, kPush);
  s.form(21);
  Phase& about = s.add(3);
  about.weight = on(1, 0.8);
  about.face_deg = -90;
  s.arms(about, 1, kFistBelly, kAcross);
  s.step(1, 0.4, 0.2, 2);
  s.step(0, 0.45, -0.22, 2);
  Phase& punch = s.add(2);
  punch.weight = on(0, 0.7);
  s.arms(punch, 1, kPunch, kParry);
  s.form(22);
  Phase& close_back = s.add(2.5);
  close_back.weight = on(1, 0.7);
  s.both_arms(close_back, kWithdraw);
  Phase& close_push = s.add(2.5);
  close_push.weight = on(0, 0.7);
  s.both_arms(close_push, kPush);
  s.form(23);
  Phase& open = s.add(3);
  open.weight = on(1, 0.7);
  open.face_deg = 0;
  s.both_arms(open, kOpenHigh);
  s.step(0, 0, -0.36, 2);
  Phase& cross = s.add(3);
  cross.weight = 0.5;
  cross.sink = 0.3;
  s.both_arms(cross, kCrossed);
  s.form(24);
  s.both_arms(s.add(3), kRaised);
  Phase& lower = s.add(3);
  lower.sink = 0;
  s.both_arms(lower, kDown);
  s.step(0, 0, -0.12, 2);
  s.add(2).weight = 0.5;

  std::vector<Phase> score = s.take();
  for (std::size_t i = 0; i < score.size(); ++i) score[i].key = static_cast<int>(i);
  return score;
}

std::vector<Phase> with_mistake(std::vector<Phase> score, Mistake mistake, int form) {
  if (mistake == Mistake::kNone) return score;
  int last = -1;
  for (const Phase& p : score)
    if (p.form == form) last = std::max(last, p.repetition);
  if (last < 0 || (mistake == Mistake::kSkip && last == 0)) return score;
  auto first = std::find_if(score.begin(), score.end(), [&](const Phase& p) { return p.form == form && p.repetition == last; });
  auto end = std::find_if(first, score.end(), [&](const Phase& p) { return p.form != form || p.repetition != last; });
  if (mistake == Mistake::kSkip) {
    score.erase(first, end);
    return score;
  }
  std::vector<Phase> extra(first, end);
  for (Phase& p : extra) {
    p.key = -1;
    p.repetition = last + 1;
  }
  score.insert(end, extra.begin(), extra.end());
  return score;
}

}  // namespace mvalign::sim
