#include "sim/camera/observe.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "sim/render/body_capsules.hpp"

namespace mvalign::sim {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

bool in_image(const Intrinsics& in, const Vector2d& px) {
  return px.x() >= 0 && px.y() >= 0 && px.x() < in.width_px && px.y() < in.height_px;
}

Keypoint2 keypoint(const Vector2d& px, float confidence) {
  return {static_cast<float>(px.x()), static_cast<float>(px.y()), confidence};
}

// Left/right limb pairs a detector confuses: elbows and wrists, knees and ankles.
constexpr std::array<std::array<std::pair<Joint, Joint>, 2>, 2> kSwapPairs = {{
    {{{Joint::kLElbow, Joint::kRElbow}, {Joint::kLWrist, Joint::kRWrist}}},
    {{{Joint::kLKnee, Joint::kRKnee}, {Joint::kLAnkle, Joint::kRAnkle}}},
}};

}  // namespace

Status DetectorModel::check() const {
  for (double s : spread_px)
    if (!(s >= 0 && s < 200)) return invalid_argument("detector spread_px must be in [0, 200)");
  for (double p : {heavy_tail_probability, miss_probability, hidden_miss_probability, swap_start_probability,
                   outlier_probability, ghost_start_probability})
    if (!(p >= 0 && p <= 1)) return invalid_argument("detector probabilities must be in [0, 1]");
  if (!(reference_height_px >= 0)) return invalid_argument("detector reference_height_px must be >= 0");
  if (!(swap_mean_frames >= 1 && ghost_mean_frames >= 1)) return invalid_argument("detector burst lengths must be >= 1 frame");
  return Status::ok();
}

DetectorModel DetectorModel::simple(double sd_px, double miss, double outlier) {
  DetectorModel m;
  m.spread_px.fill(sd_px);
  m.miss_probability = miss;
  m.outlier_probability = outlier;
  return m;
}

DetectorModel DetectorModel::cpm_like() {
  DetectorModel m;
  m.reference_height_px = 550;
  // Per joint spread [px] and bias (forward, outward, up) [m]: shoulders and hips are marked on
  // the body's outline above and outside the joint centres; the head point is the nose.
  const std::array<std::pair<double, Vector3d>, kJointCount> per_joint = {{
      {6.0, {0.00, 0.015, 0.025}},   // r_shoulder
      {6.5, {0.00, 0.01, 0.00}},     // r_elbow
      {8.0, {0.015, 0.00, 0.01}},    // r_wrist (towards the hand)
      {6.0, {0.00, 0.015, 0.025}},   // l_shoulder
      {6.5, {0.00, 0.01, 0.00}},     // l_elbow
      {8.0, {0.015, 0.00, 0.01}},    // l_wrist
      {7.0, {0.01, 0.02, 0.03}},     // r_hip
      {6.5, {0.015, 0.00, -0.01}},   // r_knee
      {6.0, {0.01, 0.00, -0.015}},   // r_ankle
      {7.0, {0.01, 0.02, 0.03}},     // l_hip
      {6.5, {0.015, 0.00, -0.01}},   // l_knee
      {6.0, {0.01, 0.00, -0.015}},   // l_ankle
      {5.0, {0.06, 0.00, -0.02}},    // head: the nose, in front of and below the head's centre
      {5.0, {0.00, 0.00, 0.015}},    // neck
  }};
  for (int j = 0; j < kJointCount; ++j) {
    m.spread_px[static_cast<std::size_t>(j)] = per_joint[static_cast<std::size_t>(j)].first;
    m.bias_m[static_cast<std::size_t>(j)] = per_joint[static_cast<std::size_t>(j)].second;
  }
  m.heavy_tail_probability = 0.05;
  m.heavy_tail_scale = 3.0;
  m.miss_probability = 0.002;
  m.hidden_miss_probability = 0.07;
  m.hidden_spread_scale = 2.0;
  m.swap_start_probability = 0.001;
  m.swap_mean_frames = 10;
  m.outlier_probability = 0.004;
  m.outliers_anywhere = false;
  m.ghost_start_probability = 0.002;
  m.ghost_mean_frames = 20;
  m.confidence = 0.85f;
  m.confidence_jitter = 0.05f;
  return m;
}

Observation observe_scenes(const std::vector<FrameScene>& scenes, double video_rate_hz, double stature_m,
                           const DetectorModel& model, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> uniform(0, 1);
  auto chance = [&](double p) { return p > 0 && uniform(rng) < p; };
  auto burst = [&](double mean_frames) {
    return 1 + static_cast<int>(std::geometric_distribution<int>(1.0 / mean_frames)(rng));
  };
  Observation o;
  const std::size_t n = scenes.size();
  for (KeypointSequence* k : {&o.detected, &o.truth}) {
    k->rate_hz = video_rate_hz;
    k->layout = "canonical";
    if (n > 0) {
      k->image_width_px = scenes[0].camera.intrinsics.width_px;
      k->image_height_px = scenes[0].camera.intrinsics.height_px;
    }
    k->frame_index.resize(n);
    k->keypoints.resize(n * kJointCount);
    k->person_count.assign(n, 1);
  }
  o.hidden.assign(n * kJointCount, 0);
  o.swapped.assign(n * 2, 0);
  std::array<int, 2> swap_left{0, 0};
  int ghost_left = 0;
  Vector2d ghost_shift(0, 0);
  for (std::size_t row = 0; row < n; ++row) {
    const FrameScene& scene = scenes[row];
    const CameraCalibration& cam = scene.camera;
    o.detected.frame_index[row] = o.truth.frame_index[row] = static_cast<std::int64_t>(row);
    auto at = [&scene](Joint j) -> const Vector3d& { return scene.joint_in_world[static_cast<std::size_t>(index(j))]; };
    // The body's frame and how side-on it stands to the camera.
    const Vector3d eye = cam.centre_in_world();
    Vector3d right = at(Joint::kRHip) - at(Joint::kLHip);
    right.z() = 0;
    right = right.norm() > 1e-9 ? right.normalized() : Vector3d::UnitX();
    const Vector3d up = Vector3d::UnitZ(), forward = up.cross(right);
    const Vector3d pelvis = 0.5 * (at(Joint::kRHip) + at(Joint::kLHip));
    Vector3d view = pelvis - eye;
    view.z() = 0;
    const double side_on = view.norm() > 1e-9 ? 1 - std::abs(forward.dot(view.normalized())) : 0;
    const double depth = (cam.cam_from_world * pelvis).z();
    const double person_px = depth > 0.1 ? cam.intrinsics.fy_px * stature_m / depth : 0;
    const double scale = model.reference_height_px > 0 ? person_px / model.reference_height_px : 1.0;
    const std::vector<Capsule> capsules = body_capsules(scene.joint_in_world, stature_m);

    std::array<Vector2d, kJointCount> true_px{};
    std::array<bool, kJointCount> seen{};
    for (int j = 0; j < kJointCount; ++j) {
      const std::size_t ju = static_cast<std::size_t>(j);
      seen[ju] = project(cam, scene.joint_in_world[ju], &true_px[ju]) && in_image(cam.intrinsics, true_px[ju]);
      o.truth.keypoints[KeypointSequence::at(static_cast<int>(row), joint_at(j))] =
          seen[ju] ? keypoint(true_px[ju], 1.0f) : Keypoint2{};
    }
    for (int j = 0; j < kJointCount; ++j) {
      const std::size_t ju = static_cast<std::size_t>(j);
      const Joint joint = joint_at(j);
      Keypoint2& d = o.detected.keypoints[KeypointSequence::at(static_cast<int>(row), joint)];
      if (!seen[ju]) continue;
      const bool hidden = model.hidden_miss_probability > 0 && is_hidden(capsules, eye, joint, scene.joint_in_world[ju]);
      o.hidden[row * kJointCount + ju] = hidden;
      if (chance(hidden ? model.hidden_miss_probability : model.miss_probability)) continue;
      if (chance(model.outlier_probability)) {
        if (model.outliers_anywhere) {
          d = {static_cast<float>(cam.intrinsics.width_px * uniform(rng)),
               static_cast<float>(cam.intrinsics.height_px * uniform(rng)), model.outlier_confidence};
        } else {
          const std::size_t other = (ju + 1 + static_cast<std::size_t>(uniform(rng) * (kJointCount - 1))) % kJointCount;
          if (seen[other]) d = keypoint(true_px[other] + 3 * scale * Vector2d(gauss(rng), gauss(rng)), model.outlier_confidence);
        }
        continue;
      }
      const double outward = is_left(joint) ? -1 : is_right(joint) ? 1 : 0;
      const Vector3d& b = model.bias_m[ju];
      Vector2d aimed = true_px[ju];
      if (b.squaredNorm() > 0) {
        Vector2d biased;
        if (project(cam, scene.joint_in_world[ju] + b.x() * forward + b.y() * outward * right + b.z() * up, &biased)) aimed = biased;
      }
      const bool heavy = chance(model.heavy_tail_probability);
      const double sd = model.spread_px[ju] * scale * (hidden ? model.hidden_spread_scale : 1) * (heavy ? model.heavy_tail_scale : 1);
      const float c = (hidden ? model.hidden_confidence : model.confidence) * (heavy ? 0.75f : 1.0f);
      d = keypoint(aimed + sd * Vector2d(gauss(rng), gauss(rng)), model.confidence_jitter > 0 ? std::clamp(c + model.confidence_jitter * static_cast<float>(gauss(rng)), 0.05f, 1.0f) : c);
    }
    for (std::size_t limb = 0; limb < 2; ++limb) {
      if (swap_left[limb] == 0 && chance(model.swap_start_probability * (1 + 4 * side_on))) swap_left[limb] = burst(model.swap_mean_frames);
      if (swap_left[limb] == 0) continue;
      --swap_left[limb];
      o.swapped[row * 2 + limb] = 1;
      for (const auto& [l, r] : kSwapPairs[limb])
        std::swap(o.detected.keypoints[KeypointSequence::at(static_cast<int>(row), l)],
                  o.detected.keypoints[KeypointSequence::at(static_cast<int>(row), r)]);
    }
    if (ghost_left == 0 && chance(model.ghost_start_probability)) {
      ghost_left = burst(model.ghost_mean_frames);
      ghost_shift = Vector2d((uniform(rng) < 0.5 ? -1 : 1) * (0.4 + 0.4 * uniform(rng)) * person_px, 0.1 * person_px * gauss(rng));
    }
    if (ghost_left > 0) {
      --ghost_left;
      SecondPerson other{static_cast<int>(row), {}};
      for (std::size_t j = 0; j < kJointCount; ++j) {
        const Vector2d px = true_px[j] + ghost_shift + 4 * scale * Vector2d(gauss(rng), gauss(rng));
        if (seen[j] && in_image(cam.intrinsics, px) && uniform(rng) < 0.6)
          other.keypoints[j] = keypoint(px, static_cast<float>(0.2 + 0.2 * uniform(rng)));
      }
      o.others.push_back(other);
      o.detected.person_count[row] = 2;
    }
  }
  return o;
}

bool joints_at(const MocapSequence& mocap, double t_s, std::array<Vector3d, kJointCount>* joints) {
  if (mocap.frame_count == 0) return false;
  const double frame = std::clamp((t_s - mocap.start_time_s) * mocap.rate_hz, 0.0, mocap.frame_count - 1.0);
  const int f0 = std::min(static_cast<int>(frame), std::max(mocap.frame_count - 2, 0));
  const int f1 = std::min(f0 + 1, mocap.frame_count - 1);
  const double a = frame - f0;
  bool all = true;
  for (int j = 0; j < kJointCount; ++j) {
    const Joint joint = joint_at(j);
    all = all && mocap.has(f0, joint) && mocap.has(f1, joint);
    (*joints)[static_cast<std::size_t>(j)] = (1 - a) * mocap.pos(f0, joint) + a * mocap.pos(f1, joint);
  }
  return all;
}

Observation observe(const MocapSequence& mocap, const CameraCalibration& camera, const std::vector<double>& mocap_time_s,
                    double video_rate_hz, const DetectorModel& model, std::uint32_t seed) {
  std::vector<FrameScene> scenes(mocap_time_s.size());
  std::vector<std::uint8_t> complete(scenes.size());
  for (std::size_t v = 0; v < scenes.size(); ++v) {
    complete[v] = joints_at(mocap, mocap_time_s[v], &scenes[v].joint_in_world);
    scenes[v].camera = camera;
  }
  // Stature from the first frame's head height (the capsules' size only).
  double stature = 1.70;
  if (!scenes.empty()) stature = std::clamp(scenes[0].joint_in_world[static_cast<std::size_t>(index(Joint::kHead))].z() + 0.1, 1.0, 2.3);
  Observation o = observe_scenes(scenes, video_rate_hz, stature, model, seed);
  // A joint the mocap does not have is neither true nor detected.
  for (std::size_t v = 0; v < scenes.size(); ++v) {
    if (complete[v]) continue;
    const double frame = std::clamp((mocap_time_s[v] - mocap.start_time_s) * mocap.rate_hz, 0.0, mocap.frame_count - 1.0);
    const int f0 = static_cast<int>(frame), f1 = std::min(f0 + 1, mocap.frame_count - 1);
    for (int j = 0; j < kJointCount; ++j)
      if (!mocap.has(f0, joint_at(j)) || !mocap.has(f1, joint_at(j)))
        o.truth.keypoints[KeypointSequence::at(static_cast<int>(v), joint_at(j))] =
            o.detected.keypoints[KeypointSequence::at(static_cast<int>(v), joint_at(j))] = {};
  }
  return o;
}

CameraCalibration look_at(const Intrinsics& intrinsics, const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  CameraCalibration c;
  c.intrinsics = intrinsics;
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  c.cam_from_world = Rigid3::from_matrix(R, -R * centre);
  c.has_pose = true;
  return c;
}

}  // namespace mvalign::sim
