// OpenPose JSON keypoints (format 1.x: {"people": [{"person_id": [..], "pose_keypoints_2d": [x, y, c, ...]}]}):
// one file per frame, or a folder of them. The frame index is the last number in the file name
// ("cam01.0012.json", "video_000000000012_keypoints.json"). The main person of a frame is the
// one with the largest summed confidence over the canonical joints.
#pragma once

#include <array>
#include <filesystem>
#include <span>

#include "core/keypoint_layouts.hpp"
#include "core/sequence.hpp"
#include "core/status.hpp"
#include "formats/keypoint_formats.hpp"

namespace mvalign {

// All people of one frame, as raw (x, y, c) arrays in the detector's layout.
struct OpenPoseFrame {
  std::vector<std::vector<float>> people;
  std::vector<int> person_ids;
};

Result<OpenPoseFrame> parse_openpose_frame(std::string_view text, std::string_view name);

// A single file or a folder of *.json files.
Result<KeypointSequence> read_openpose(const std::filesystem::path& path, const KeypointReadOptions& options = {});

// One frame's people as OpenPose JSON (version 1.3) in the BODY_25 layout: points no canonical
// joint gives are zero (undetected), except MidHip, the mean of the hips as OpenPose reports it.
std::string write_openpose_frame(std::span<const std::array<Keypoint2, kJointCount>> people);

// Frame number from a file name, or -1.
std::int64_t frame_number_from_name(std::string_view file_name);

}  // namespace mvalign
