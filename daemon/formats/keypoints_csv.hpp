// 2D keypoints of one person per video frame as CSV:
//   # rate_hz: 30            optional
//   frame,r_shoulder_x,r_shoulder_y,r_shoulder_c,...   (canonical joint names; any subset, any order)
// A joint with an empty cell or confidence 0 is not detected in that frame.
#pragma once

#include <filesystem>

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

Result<KeypointSequence> parse_keypoints_csv(std::string_view text, std::string_view name);
Result<KeypointSequence> read_keypoints_csv(const std::filesystem::path& path);
std::string write_keypoints_csv(const KeypointSequence& keypoints);

}  // namespace mvalign
