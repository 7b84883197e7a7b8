// What `mvalign align` writes: alignment.csv (one row per video frame), alignment.json (the full
// record) and report.md (tables of the result), and what `mvalign eval` reads back.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "align/pipeline/offline_aligner.hpp"
#include "core/status.hpp"

namespace mvalign::app {

// video_frame, mocap_time_s, then <joint>_x, <joint>_y for the 14 canonical joints.
std::string alignment_csv(const AlignmentRecord& record);
std::string alignment_json(const AlignmentRecord& record, const std::string& inputs_json);
std::string alignment_report(const AlignmentRecord& record, const std::string& title);

// A table of 2D joints per video frame in the alignment.csv layout (also the ground-truth
// layout of the simulator): times and joints; NaN where absent.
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

// Per-joint error statistics in the layout of the paper's Table 1.
struct JointErrors {
  double mean = 0, sd = 0, median = 0, located_percent = 0;
  int count = 0;
};
struct ErrorTable {
  std::array<JointErrors, kJointCount> joints;
  JointErrors all;
};
// Errors of `estimate` against `truth` on the frames both have; a joint absent from the
// estimate counts as not located.
ErrorTable error_table(const JointTable& truth, const JointTable& estimate);
std::string format_error_tables(const ErrorTable& ours, const ErrorTable* raw);

}  // namespace mvalign::app
