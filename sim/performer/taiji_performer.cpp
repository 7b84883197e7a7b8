#include "sim/performer/taiji_performer.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "sim/performer/smooth_process.hpp"

namespace mvalign::sim {
namespace {

using Eigen::Vector2d;

constexpr double kDeg = M_PI / 180;
constexpr int kChannels = 20;
using Channels = Eigen::Matrix<double, kChannels, 1>;
// Channels 0-3 are the feet (x, y of left and right), 4-5 the held lift of each foot.
constexpr int kFeet = 4, kLift = 4;

Channels flatten(const BodyPose& p) {
  Channels c;
  c << p.foot_m[0], p.foot_m[1], p.foot_lift_m[0], p.foot_lift_m[1], p.weight, p.sink, p.heading_deg, p.waist_deg,
      p.lean_deg, p.head_deg, p.arm[0].flex_deg, p.arm[0].abd_deg, p.arm[0].bend_deg, p.arm[0].reach, p.arm[1].flex_deg,
      p.arm[1].abd_deg, p.arm[1].bend_deg, p.arm[1].reach;
  return c;
}

BodyPose unflatten(const Channels& c) {
  BodyPose p;
  p.foot_m = {Vector2d(c[0], c[1]), Vector2d(c[2], c[3])};
  p.foot_lift_m = {c[4], c[5]};
  p.weight = c[6];
  p.sink = c[7];
  p.heading_deg = c[8];
  p.waist_deg = c[9];
  p.lean_deg = c[10];
  p.head_deg = c[11];
  p.arm[0] = {c[12], c[13], c[14], c[15]};
  p.arm[1] = {c[16], c[17], c[18], c[19]};
  return p;
}

double smoothstep(double u) { return u * u * u * (10 + u * (-15 + 6 * u)); }

// Monotone cubic Hermite tangents (Fritsch-Carlson): no overshoot, zero slope at extremes, so
// a weight never leaves [0, 1] and a held position stays held.
std::vector<Channels> tangents(const std::vector<Channels>& key, const std::vector<double>& t) {
  const std::size_t n = key.size();
  std::vector<Channels> m(n, Channels::Zero());
  for (std::size_t i = 1; i + 1 < n; ++i) {
    for (int c = 0; c < kChannels; ++c) {
      const double d0 = (key[i][c] - key[i - 1][c]) / (t[i] - t[i - 1]);
      const double d1 = (key[i + 1][c] - key[i][c]) / (t[i + 1] - t[i]);
      if (d0 * d1 <= 0) continue;
      const double centred = (key[i + 1][c] - key[i - 1][c]) / (t[i + 1] - t[i - 1]);
      m[i][c] = std::copysign(std::min({std::abs(centred), 3 * std::abs(d0), 3 * std::abs(d1)}), centred);
    }
  }
  return m;
}

// The target pose at the end of `phase`, from the pose at its start.
BodyPose apply(const BodyPose& from, const Phase& phase, const TaijiOptions& o, std::mt19937& rng) {
  std::normal_distribution<double> n(0, o.pose_variation);
  const double size = o.body.stature_m / 1.70, legs = o.amplitude, arms = 0.6 + 0.4 * o.amplitude;
  BodyPose p = from;
  if (phase.face_deg) p.heading_deg = *phase.face_deg + 4 * n(rng);
  if (phase.weight) p.weight = std::clamp(*phase.weight + 0.04 * n(rng), 0.0, 1.0);
  if (phase.sink) p.sink = std::max(0.0, legs * *phase.sink + 0.05 * n(rng));
  if (phase.waist_deg) p.waist_deg = arms * *phase.waist_deg + 4 * n(rng);
  if (phase.lean_deg) p.lean_deg = legs * *phase.lean_deg;
  if (phase.head_deg) p.head_deg = *phase.head_deg + 5 * n(rng);
  const ArmPose rest;
  for (std::size_t s = 0; s < 2; ++s) {
    if (phase.hold_lift_m[s]) p.foot_lift_m[s] = size * legs * *phase.hold_lift_m[s];
    if (!phase.arm[s]) continue;
    const ArmPose& a = *phase.arm[s];
    p.arm[s] = {rest.flex_deg + arms * (a.flex_deg - rest.flex_deg) + 6 * n(rng),
                rest.abd_deg + arms * (a.abd_deg - rest.abd_deg) + 6 * n(rng), a.bend_deg + 6 * n(rng),
                a.reach + 0.1 * n(rng)};
  }
  if (phase.step_foot == 0 || phase.step_foot == 1) {
    const std::size_t moving = static_cast<std::size_t>(phase.step_foot), stance = 1 - moving;
    const double h = p.heading_deg * kDeg, stride = size * (0.7 + 0.3 * o.amplitude);
    const Vector2d forward(-std::sin(h), std::cos(h)), right(std::cos(h), std::sin(h));
    // A normal stance width does not shrink with skill; step length and wide stances do.
    const double lateral = phase.step_m.y(), normal = std::clamp(lateral, -0.3, 0.3);
    const Vector2d step = stride * phase.step_m.x() * forward + (size * normal + stride * (lateral - normal)) * right;
    p.foot_m[moving] = p.foot_m[stance] + step + 0.03 * Vector2d(n(rng), n(rng));
  }
  return p;
}

// The walk back to the start after a repetition, a phase at a time from the pose it has reached
// (feet, heading): face the start, steps of at most 0.4 m with the weight onto the stance foot
// before each, then the routine's heading and the feet together at the start, arms at rest.
// Headings are absolute as in the score (it ends facing 0), so a turn is at most 180 degrees.
class WalkBack {
 public:
  WalkBack(const BodyPose& from, const TaijiOptions& o) : size_(o.body.stature_m / 1.70), stride_(size_ * (0.7 + 0.3 * o.amplitude)) {
    const Vector2d mid = 0.5 * (from.foot_m[0] + from.foot_m[1]);
    const Vector2d to_start = -mid;  // the routine starts with the feet about the origin
    const double distance = to_start.norm();
    heading_deg_ = std::atan2(-to_start.x(), to_start.y()) / kDeg;
    const int steps = distance < 0.2 ? 0 : static_cast<int>(std::ceil(distance / 0.4));
    for (int i = 1; i <= steps; ++i) {
      const int foot = (i - 1) % 2;
      const Vector2d h(std::cos(heading_deg_ * kDeg), std::sin(heading_deg_ * kDeg));  // the walk's right
      targets_.push_back({foot, mid + to_start * (static_cast<double>(i) / steps) + side(foot) * 0.1 * size_ * h, heading_deg_});
    }
    for (int foot : {0, 1}) targets_.push_back({foot, Vector2d(side(foot) * 0.06 * size_, 0), 0.0});
  }
  bool done() const { return next_ >= 2 * targets_.size(); }
  // The next phase: a weight shift, or the step after it (aimed from where the stance foot is).
  Phase next(const BodyPose& now, int key) {
    const Target& t = targets_[next_ / 2];
    Phase p;
    p.key = key;
    if (next_++ % 2 == 0) {
      p.seconds = 0.8 + std::abs(t.heading_deg - now.heading_deg) / 45;  // turning in place: 45 degrees a second
      p.weight = t.foot == 1 ? 0.05 : 0.95;  // onto the other foot
      p.face_deg = t.heading_deg;
      p.sink = 0;
      p.waist_deg = p.lean_deg = p.head_deg = 0;
      p.arm = {ArmPose{}, ArmPose{}};
      return p;
    }
    p.seconds = 1.0;
    p.step_foot = t.foot;
    p.step_lift_m = 0.05;
    const Vector2d step = t.foot_m - now.foot_m[static_cast<std::size_t>(1 - t.foot)];
    const double h = t.heading_deg * kDeg;
    const Vector2d forward(-std::sin(h), std::cos(h)), right(std::cos(h), std::sin(h));
    p.step_m = {step.dot(forward) / stride_, step.dot(right) / size_};  // apply() scales them back
    if (next_ == 2 * targets_.size()) p.weight = 0.5;
    return p;
  }

 private:
  struct Target {
    int foot;
    Vector2d foot_m;
    double heading_deg;
  };
  static double side(int foot) { return foot == 0 ? -1 : 1; }
  double size_, stride_, heading_deg_ = 0;
  std::vector<Target> targets_;
  std::size_t next_ = 0;
};

}  // namespace

Status TaijiOptions::check() const {
  MVALIGN_RETURN_IF_ERROR(body.check());
  if (!(amplitude >= 0.3 && amplitude <= 1.3)) return invalid_argument("amplitude must be in [0.3, 1.3]");
  if (!(tempo > 0.25 && tempo < 4)) return invalid_argument("tempo must be in (0.25, 4)");
  if (!(tempo_variation >= 0 && tempo_variation <= 0.8)) return invalid_argument("tempo_variation must be in [0, 0.8]");
  if (!(pose_variation >= 0 && pose_variation <= 3)) return invalid_argument("pose_variation must be in [0, 3]");
  if (!(duration_s >= 10 && duration_s <= 3600)) return invalid_argument("duration_s must be in [10, 3600]");
  if (repetitions < 1 || repetitions > 100) return invalid_argument("repetitions must be in [1, 100]");
  if (!(lead_in_s >= 0 && lead_out_s >= 0 && lead_in_s + lead_out_s < 600)) return invalid_argument("lead_in_s and lead_out_s must be >= 0");
  if (!(rate_hz >= 10 && rate_hz <= 1000)) return invalid_argument("rate_hz must be in [10, 1000]");
  return Status::ok();
}

Result<Performance> perform_taiji(const TaijiOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  std::mt19937 rng(o.seed);
  const std::vector<Phase> canonical = taiji24_score();
  double nominal_s = 0;
  for (const Phase& p : canonical) nominal_s += p.seconds;
  Performance perf;
  const std::vector<Phase> first = with_mistake(canonical, o.mistake, o.mistake_form);  // a mistake is made once
  const SmoothProcess tempo_curve(rng, 20, 90, 12);
  std::normal_distribution<double> n(0, o.pose_variation);

  // Keyframes: the start pose (feet together, arms down), then the end of every phase.
  std::vector<Channels> key;
  std::vector<double> t_key;
  BodyPose pose;
  pose.foot_m = {Vector2d(-0.06, 0) * o.body.stature_m / 1.7, Vector2d(0.06, 0) * o.body.stature_m / 1.7};
  key.push_back(flatten(pose));
  t_key.push_back(o.lead_in_s);
  double score_s = 0;
  auto perform = [&](Phase phase, double scale) {
    const double pace = o.tempo * (1 + o.tempo_variation * tempo_curve(score_s + 0.5 * phase.seconds));
    const double seconds = phase.seconds * scale * std::clamp(1 + 0.08 * n(rng), 0.7, 1.3) / pace;
    score_s += phase.seconds;
    pose = apply(pose, phase, o, rng);
    key.push_back(flatten(pose));
    t_key.push_back(t_key.back() + seconds);
    perf.score.push_back(std::move(phase));
  };
  for (int r = 0; r < o.repetitions; ++r) {
    for (Phase phase : r == 0 ? first : canonical) {
      if (phase.key >= 0) phase.key += r * kRepetitionKeys;
      perform(std::move(phase), o.duration_s / nominal_s);
    }
    if (r + 1 == o.repetitions) break;
    int step = 0;
    for (WalkBack walk(pose, o); !walk.done();) perform(walk.next(pose, r * kRepetitionKeys + kWalkKeys + step++), 1.0);
  }
  perf.phase_start_s = t_key;
  const std::vector<Channels> slope = tangents(key, t_key);

  MocapSequence& m = perf.mocap;
  m.source.path = "taiji performer seed " + std::to_string(o.seed);
  m.source.format = "synthetic";
  m.source.units = "m";
  m.source.up_axis = "Z";
  m.rate_hz = o.rate_hz;
  m.resize(static_cast<int>(std::ceil((t_key.back() + o.lead_out_s) * o.rate_hz)));
  const Eigen::Matrix3d world_from_score = Eigen::AngleAxisd(o.start_heading_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d start(o.start_m.x(), o.start_m.y(), 0);
  std::size_t k = 0;
  for (int f = 0; f < m.frame_count; ++f) {
    const double t = f / o.rate_hz;
    while (k + 2 < t_key.size() && t >= t_key[k + 1]) ++k;
    const double dt = t_key[k + 1] - t_key[k];
    const double u = std::clamp((t - t_key[k]) / dt, 0.0, 1.0);
    // Cubic Hermite for the body, smoothstep for the feet: a planted foot does not slide.
    const double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = u * u * u - 2 * u * u + u, h01 = 1 - h00, h11 = u * u * u - u * u;
    Channels c = h00 * key[k] + h10 * dt * slope[k] + h01 * key[k + 1] + h11 * dt * slope[k + 1];
    const double s = smoothstep(u);
    c.head<kFeet>() = (1 - s) * key[k].head<kFeet>() + s * key[k + 1].head<kFeet>();
    c.segment<2>(kLift) = (1 - s) * key[k].segment<2>(kLift) + s * key[k + 1].segment<2>(kLift);
    if (k < perf.score.size() && (t >= t_key[k] && t < t_key[k + 1])) {
      const Phase& phase = perf.score[k];
      if (phase.step_foot == 0 || phase.step_foot == 1)
        c[kLift + phase.step_foot] += o.amplitude * phase.step_lift_m * std::sin(M_PI * u);
    }
    const auto joints = pose_joints(unflatten(c), o.body);
    for (int j = 0; j < kJointCount; ++j) {
      const std::size_t at = MocapSequence::at(f, joint_at(j));
      m.joint_in_world_m[at] = world_from_score * joints[static_cast<std::size_t>(j)] + start;
      m.valid[at] = 1;
    }
  }
  return perf;
}

double matching_time(const Performance& from, double t, const Performance& to) {
  const std::vector<double>& a = from.phase_start_s;
  const std::vector<double>& b = to.phase_start_s;
  if (t <= a.front()) return b.front() - (a.front() - t);
  if (t >= a.back()) return b.back() + (t - a.back());
  const std::size_t p = static_cast<std::size_t>(std::upper_bound(a.begin(), a.end(), t) - a.begin()) - 1;
  const double u = (t - a[p]) / (a[p + 1] - a[p]);
  // An extra phase of `from`: hold at the end of the last phase both perform.
  int key = from.score[p].key;
  bool hold = false;
  for (std::size_t q = p; key < 0 && q > 0; --q) {
    key = from.score[q - 1].key;
    hold = true;
  }
  if (key < 0) return b.front();
  // The phase of `to` with this key, or the first one after it (a skipped phase).
  std::size_t q = 0;
  while (q < to.score.size() && (to.score[q].key < key)) ++q;
  if (q == to.score.size()) return b.back();
  if (to.score[q].key != key) return b[q];
  return hold ? b[q + 1] : b[q] + u * (b[q + 1] - b[q]);
}

}  // namespace mvalign::sim
