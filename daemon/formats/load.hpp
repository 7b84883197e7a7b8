// One entry point per kind of input, choosing the reader from the file extension.
#pragma once

#include <filesystem>

#include "core/sequence.hpp"
#include "core/status.hpp"
#include "formats/bvh.hpp"
#include "formats/keypoint_formats.hpp"
#include "formats/openpose_json.hpp"
#include "formats/plugin_gait.hpp"
#include "formats/trc.hpp"

namespace mvalign {

struct MocapLoadOptions {
  BvhReadOptions bvh;
  PointTableOptions points;       // TRC and CSV
  PluginGaitOptions plugin_gait;
  bool allow_truncated = false;   // C3D: keep the complete frames of a truncated file
};

enum class FileKind { kUnknown, kC3d, kBvh, kTrc, kPointCsv, kKeypoints, kCalibration, kMessage, kJointTable, kRecording };
FileKind guess_file_kind(const std::filesystem::path& path);
const char* file_kind_name(FileKind kind);

// Canonical 3D joints from C3D, BVH, TRC or CSV.
Result<MocapSequence> load_mocap(const std::filesystem::path& path, const MocapLoadOptions& options = {});
// Labelled markers from C3D, TRC or CSV (not BVH, which has joints only).
Result<MarkerSequence> load_markers(const std::filesystem::path& path, const MocapLoadOptions& options = {});
// 2D keypoints in any format of formats/keypoint_formats.cpp (OpenPose JSON, keypoints CSV, MediaPipe).
Result<KeypointSequence> load_keypoints(const std::filesystem::path& path, const KeypointReadOptions& options = {});

}  // namespace mvalign
