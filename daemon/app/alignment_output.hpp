// What `mvalign align` writes: alignment.csv (one row per video frame), alignment.json (the full
// record) and report.md (tables of the result), and what `mvalign eval` reads back.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "align/pipeline/offline_aligner.hpp"
#include "core/status.hpp"
#include "formats/joint_table.hpp"

namespace mvalign::app {

// video_frame, mocap_time_s, then <joint>_x, <joint>_y for the 14 canonical joints.
std::string alignment_csv(const AlignmentRecord& record);
std::string alignment_json(const AlignmentRecord& record, const std::string& inputs_json);
std::string alignment_report(const AlignmentRecord& record, const std::string& title);
// One line for a starting warp tried: where it put the video and how well it fitted.
std::string describe_hypothesis(const StartHypothesis& h);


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
