#include "align/pipeline/limb_labels.hpp"

#include <array>
#include <utility>

#include "align/pipeline/frame_joints.hpp"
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
    const FrameDetections d = usable_detections(*keypoints, r, o.min_confidence);
    const std::array<Eigen::Vector2d, kJointCount>& detected = d.px;
    std::array<Eigen::Vector2d, kJointCount> proj = zero_per_joint<Eigen::Vector2d>();
    std::array<bool, kJointCount> usable{};
    for (int j = 0; j < kJointCount; ++j) {
      const auto k = static_cast<std::size_t>(j);
      proj[k] = projected.row(r).segment<2>(2 * j).transpose();
      usable[k] = d.usable[k] && proj[k].allFinite();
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
