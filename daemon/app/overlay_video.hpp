// Video files for the CLI: the overlay of an alignment on the video it came from (projected mocap
// skeleton and detected joints on every frame), and a plain rendering of a skeleton sequence
// (the sample session's stand-in for camera footage). The file's extension says how: .mp4 is
// H.264 (OpenCV's FFmpeg backend; the 5-minute overlay is about 40 times smaller than Motion
// JPEG), .avi Motion JPEG.
#pragma once

#include <filesystem>

#include "align/pipeline/offline_aligner.hpp"
#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign::app {

// Reads `video`, draws each aligned frame's projected skeleton (blue) and detected joints
// (magenta), writes `out` (.mp4 or .avi). Returns the number of frames written.
Result<int> write_overlay_video(const std::filesystem::path& video, const AlignmentRecord& record,
                                const KeypointSequence& detections, const std::filesystem::path& out);

// The frame rate a video file states [Hz]; 0 when it states none.
Result<double> video_frame_rate(const std::filesystem::path& video);

// Draws `joints` (one row per video frame) as a grey stick figure on a light background.
Status write_skeleton_video(const KeypointSequence& joints, int width_px, int height_px, double rate_hz,
                            const std::filesystem::path& out);

}  // namespace mvalign::app
