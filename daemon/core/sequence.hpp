// Time series of markers, canonical 3D joints and 2D keypoints. Frame-major contiguous storage
// ([frame * count + point]) keeps a 5-minute session in a few MB and cache-friendly.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/joints.hpp"

namespace mvalign {

// Where a sequence came from and how it was converted to internal units (metres, Z up).
struct SourceInfo {
  std::string path;          // file or stream it was read from
  std::string format;        // "c3d", "bvh", "trc", "csv", "openpose-json", ...
  std::string units;         // units in the source ("mm", "cm", "m", "in", "px")
  std::string up_axis;       // up axis in the source ("Z", "Y"); converted to Z up
  std::string notes;         // how joints were derived, what was guessed
  std::vector<std::string> warnings;  // data problems worth telling the user (gaps, truncation)
};

// Labelled 3D markers (C3D, TRC) as recorded.
struct MarkerSequence {
  SourceInfo source;
  double rate_hz = 0;
  std::int64_t first_frame = 0;            // frame number of row 0, as numbered in the file
  std::vector<std::string> names;
  int frame_count = 0;
  std::vector<Eigen::Vector3d> position_m; // marker_in_world [m], [frame * names.size() + marker]
  std::vector<std::uint8_t> valid;         // 0: gap (occluded / invalid sample)
  std::vector<float> residual_m;           // reconstruction residual [m], -1 unknown

  int marker_count() const { return static_cast<int>(names.size()); }
  std::size_t at(int frame, int marker) const {
    return static_cast<std::size_t>(frame) * names.size() + static_cast<std::size_t>(marker);
  }
  int find(std::string_view name) const;   // -1 when absent; exact match, then case-insensitive
  void resize(int frames);                 // fills with invalid samples
};

// Canonical joints in the mocap world [m], Z up.
struct MocapSequence {
  SourceInfo source;
  double rate_hz = 0;
  double start_time_s = 0;                 // time of frame 0 on the source clock [s]
  int frame_count = 0;
  std::vector<Eigen::Vector3d> joint_in_world_m;  // [frame * kJointCount + joint]
  std::vector<std::uint8_t> valid;

  static std::size_t at(int frame, Joint j) {
    return static_cast<std::size_t>(frame) * kJointCount + static_cast<std::size_t>(index(j));
  }
  void resize(int frames);
  bool has(int frame, Joint j) const { return valid[at(frame, j)] != 0; }
  const Eigen::Vector3d& pos(int frame, Joint j) const { return joint_in_world_m[at(frame, j)]; }
  double duration_s() const { return rate_hz > 0 ? frame_count / rate_hz : 0; }
};

// The joints as a labelled point set named by canonical joint ("r_shoulder", ...): for writing
// joint centres to C3D, TRC or CSV.
MarkerSequence joints_as_markers(const MocapSequence& joints);

struct Keypoint2 {
  float x_px = 0;
  float y_px = 0;
  float confidence = 0;   // 0: not detected
};

// Canonical 2D joints of the main person of each video frame.
struct KeypointSequence {
  SourceInfo source;
  std::string layout;                       // detector layout the joints were mapped from
  double rate_hz = 0;                       // 0 when the source does not say
  int image_width_px = 0, image_height_px = 0;  // 0 when unknown
  std::vector<std::int64_t> frame_index;    // video frame of each row
  std::vector<Keypoint2> keypoints;         // [row * kJointCount + joint]
  std::vector<std::uint8_t> person_count;   // people the detector saw in that frame

  int frame_count() const { return static_cast<int>(frame_index.size()); }
  static std::size_t at(int row, Joint j) {
    return static_cast<std::size_t>(row) * kJointCount + static_cast<std::size_t>(index(j));
  }
  bool has(int row, Joint j) const { return keypoints[at(row, j)].confidence > 0; }
};

}  // namespace mvalign
