// Mapping tables from detector and dataset keypoint layouts to the canonical joint set.
//
// A canonical joint is one source point, or the mean of two (neck = mid-shoulders where a layout
// has no neck); it is valid only when all its sources are. "head" is the nose in every 2D
// detector layout (the best-detected head point); mocap sources define head as the centre of
// the head (the two differ by a few cm, which the per-frame offset absorbs).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "core/joints.hpp"
#include "core/sequence.hpp"

namespace mvalign {

struct KeypointLayout {
  std::string_view name;         // "body25", "body25b", "coco17", "coco18", "mediapipe33", ...
  std::string_view description;
  int point_count;
  // Per canonical joint: source indices, -1 for unused.
  std::array<std::array<std::int8_t, 2>, kJointCount> sources;
};

std::span<const KeypointLayout> keypoint_layouts();
const KeypointLayout* find_keypoint_layout(std::string_view name);

// Canonical joint from a flat (x, y, confidence) array of layout.point_count points.
// Points with confidence <= 0 or non-finite coordinates are missing.
Keypoint2 map_keypoint(const KeypointLayout& layout, const float* xyc, Joint j);

// Same for 3D points (x, y, z, confidence), e.g. Panoptic COCO-19 or Human3.6M.
bool map_point3(const KeypointLayout& layout, const double* xyzc, Joint j, Eigen::Vector3d* out);

// BODY_25 and BODY_25B both have 25 points. Tells them apart from the data: in BODY_25 point 1
// (neck) lies midway between points 2 and 5 (the shoulders) and point 8 (mid-hip) between 9 and
// 12 (the hips); in BODY_25B those are eyes, shoulders, elbows and wrists. Returns nullptr when
// no frame has the points to decide.
const KeypointLayout* guess_25_point_layout(std::span<const float> xyc_frames);

}  // namespace mvalign
