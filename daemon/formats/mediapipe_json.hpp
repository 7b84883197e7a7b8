// MediaPipe Pose landmarks as JSON: each frame a NormalizedLandmarkList as protobuf's JSON
// mapping writes it (google.protobuf.json_format.MessageToJson of pose_landmarks):
//   {"landmark": [{"x": 0.51, "y": 0.32, "z": -0.21, "visibility": 0.99}, ... 33 of them]}
// A file holds a JSON array of such frames, or one per line (JSON Lines); frame i of the file is
// video frame i; an empty list (or {}) is a frame without a detection. x and y are normalised
// to the image, so the image size must be given; confidence is the landmark's visibility (1
// where the field is absent, as proto2 leaves it unset). Layout: mediapipe33.
#pragma once

#include <filesystem>
#include <string_view>

#include "core/sequence.hpp"
#include "core/status.hpp"
#include "formats/keypoint_formats.hpp"

namespace mvalign {

// Whether the first bytes of a file look like it (a "landmark" key before any OpenPose "people").
bool looks_like_mediapipe_landmarks(std::string_view head);
Result<KeypointSequence> parse_mediapipe_landmarks(std::string_view text, std::string_view name, const KeypointReadOptions& options);
Result<KeypointSequence> read_mediapipe_landmarks(const std::filesystem::path& path, const KeypointReadOptions& options);

}  // namespace mvalign
