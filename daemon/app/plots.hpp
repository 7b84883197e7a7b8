// PNG plots for the report, drawn with OpenCV: line plots with axes, ticks and a legend, and
// one bar chart. Enough to see a warp, an error over time and a per-joint table at a glance.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "align/pipeline/offline_aligner.hpp"
#include "core/status.hpp"
#include "formats/joint_table.hpp"

namespace mvalign::app {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::array<int, 3> bgr{200, 80, 30};
};

Status write_line_plot(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                       const std::string& y_label, const std::vector<Series>& series);
Status write_bar_plot(const std::filesystem::path& png, const std::string& title, const std::string& y_label,
                      const std::vector<std::string>& names, const std::vector<double>& values);

// warp.png (paper Fig. 6), residual_over_time.png (Fig. 4), within_d.png (Fig. 3) and
// per_joint.png (Table 1) of an alignment; returns the file names written.
Result<std::vector<std::string>> write_alignment_plots(const std::filesystem::path& dir, const AlignmentRecord& record,
                                                       double video_rate_hz);

// Against ground truth (`mvalign eval`): eval_warp.png (estimated and true mocap time per video
// frame), eval_error_over_time.png (mean joint error per frame, ours and the raw detections) and
// eval_within_d.png (share of joints within d px, both). `raw` may be empty.
Result<std::vector<std::string>> write_truth_plots(const std::filesystem::path& dir, const JointTable& truth, const JointTable& ours,
                                                   const JointTable& raw);

}  // namespace mvalign::app
