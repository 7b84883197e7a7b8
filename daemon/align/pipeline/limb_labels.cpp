#include "align/pipeline/limb_labels.hpp"

#include <array>
#include <utility>

#include "align/pipeline/subframe_shift.hpp"

namespace mvalign {

namespace {

// The chains below the shoulders and hips: a detector swaps them whole.
constexpr std::array<std::array<Joint, 2>, 2> kRightChains = {{{Joint::kRElbow, Joint::kRWrist}, {Joint::kRKnee, Joint::kRAnkle}}};

}  // namespace

int match_limb_labels(KeypointSequence* keypoints, const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& projected,
                      const LimbLabelOptions& o) {
  int swapped = 0;
  const int rows = std::min(keypoints->frame_count(), static_cast<int>(projected.rows()));
  for (int r = 0; r < rows; ++r) {
    std::array<Eigen::Vector2d, kJointCount> detected = zero_per_joint<Eigen::Vector2d>(), proj = zero_per_joint<Eigen::Vector2d>();
    std::array<bool, kJointCount> usable{};
    for (int j = 0; j < kJointCount; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const Keypoint2& kp = keypoints->keypoints[KeypointSequence::at(r, joint_at(j))];
      detected[k] = Eigen::Vector2d(kp.x_px, kp.y_px);
      proj[k] = projected.row(r).segment<2>(2 * j).transpose();
      usable[k] = kp.confidence >= o.min_confidence && proj[k].allFinite();
    }
    const std::optional<Eigen::Vector2d> offset = median_offset(detected, proj, usable);
    if (!offset) continue;
    auto off = [&](Joint detected_as, Joint projected_as) {
      return (detected[static_cast<std::size_t>(index(detected_as))] - proj[static_cast<std::size_t>(index(projected_as))] - *offset).norm();
    };
    for (const auto& chain : kRightChains) {
      bool all = true;
      double given = 0, mirrored = 0;
      for (Joint right : chain) {
        const Joint left = mirror(right);
        all = all && usable[static_cast<std::size_t>(index(right))] && usable[static_cast<std::size_t>(index(left))];
        given += off(right, right) + off(left, left);
        mirrored += off(right, left) + off(left, right);
      }
      if (!all || !(mirrored < o.swap_ratio * given)) continue;
      for (Joint right : chain)
        std::swap(keypoints->keypoints[KeypointSequence::at(r, right)], keypoints->keypoints[KeypointSequence::at(r, mirror(right))]);
      ++swapped;
    }
  }
  return swapped;
}

}  // namespace mvalign
