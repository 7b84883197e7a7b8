// Small helpers shared by the online aligner's files: slices of a keypoint sequence for its
// windows, and gathering the results its steps commit.
#pragma once

#include <vector>

#include "core/messages.hpp"
#include "core/sequence.hpp"

namespace mvalign {

// Rows [first, first + count) of `k`, with its rate, layout and image size.
inline KeypointSequence rows_of(const KeypointSequence& k, int first, int count) {
  KeypointSequence out;
  out.rate_hz = k.rate_hz;
  out.layout = k.layout;
  out.image_width_px = k.image_width_px;
  out.image_height_px = k.image_height_px;
  out.frame_index.assign(k.frame_index.begin() + first, k.frame_index.begin() + first + count);
  out.person_count.assign(k.person_count.begin() + first, k.person_count.begin() + first + count);
  out.keypoints.assign(k.keypoints.begin() + static_cast<std::ptrdiff_t>(first) * kJointCount,
                       k.keypoints.begin() + static_cast<std::ptrdiff_t>(first + count) * kJointCount);
  return out;
}

inline void append(std::vector<AlignmentResult>* out, std::vector<AlignmentResult> more) {
  for (AlignmentResult& r : more) out->push_back(std::move(r));
}

}  // namespace mvalign
