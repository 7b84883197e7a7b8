// A table of 2D joints per video frame in the alignment.csv layout (video_frame, mocap_time_s,
// then <joint>_x, <joint>_y for the 14 canonical joints): what `mvalign align` writes, what the
// simulator writes as ground truth, what `mvalign eval` compares.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

// Times and joints; NaN where absent.
struct JointTable {
  std::vector<std::int64_t> video_frame;
  std::vector<double> mocap_time_s;
  std::vector<std::array<Eigen::Vector2d, kJointCount>> joints;
};
Result<JointTable> parse_joint_table(std::string_view text, std::string_view name);
std::string joint_table_csv(const JointTable& table);
// The table of a keypoint sequence (missing joints as NaN), with the mocap time of each row.
JointTable joint_table(const KeypointSequence& keypoints, const std::vector<double>& mocap_time_s);
Result<JointTable> read_joint_table(const std::filesystem::path& path);

}  // namespace mvalign
