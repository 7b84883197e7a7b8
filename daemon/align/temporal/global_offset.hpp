// Global temporal alignment (paper section 3.2): a linear map mocap_time = scale * video_time +
// offset from the head-height signals, by cross-correlating their normalised derivatives (FFT),
// with a sub-frame peak, a confidence, and (beyond the paper) a small rate-drift estimate.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

// A uniformly sampled signal; value is meaningless where valid is 0.
struct SampledSignal {
  double rate_hz = 0;
  double start_s = 0;              // time of sample 0 on its own clock [s]
  std::vector<double> value;
  std::vector<std::uint8_t> valid;
  int size() const { return static_cast<int>(value.size()); }
};

// Mocap: height of the neck above the floor [m]; the floor is the 2nd percentile of ankle height.
SampledSignal mocap_head_height(const MocapSequence& mocap);
// Video: the larger vertical distance from the head to either ankle (one foot is always on the
// ground in Taiji), divided by the running median torso length (neck to mid-hip) where the frame
// has one, so that walking towards or away from the camera does not read as rising or sinking
// (beyond the paper, which uses pixels). Rows at frame_index / rate_hz; skipped frames invalid.
SampledSignal video_head_height(const KeypointSequence& keypoints, double rate_hz);

struct GlobalTemporalOptions {
  double smoothing_s = 0.25;         // moving-average window before differentiating [s]
  double min_overlap_fraction = 0.5; // lags must overlap this much of the shorter signal
  double max_gap_s = 1.0;            // longer runs of invalid samples are not interpolated
  double max_abs_offset_s = 0;       // search only |offset| <= this; 0: any
  bool estimate_drift = true;        // fit a rate correction from windowed correlations
  int drift_windows = 6;
  double drift_search_s = 2.0;       // local lag search around the global lag [s]
  Status check() const;
};

struct LinearTimeMap {
  double scale = 1.0;                // mocap seconds per video second (1 + drift)
  double offset_s = 0;               // mocap time at video time 0 [s]
  double peak_ratio = 0;             // correlation peak over the best peak away from it
  double confidence = 0;             // 1 - 1 / peak_ratio, in [0, 1]
  double peak_correlation = 0;       // normalised correlation at the peak, in [-1, 1]
  double drift_ppm = 0;              // (scale - 1) * 1e6
  int drift_windows_used = 0;
  // The next-best correlation peaks, as offsets [s] with their correlation, best first: where the
  // head-height signal is ambiguous (low confidence) a caller can test them on other evidence.
  std::vector<std::pair<double, double>> alternatives;

  double mocap_time_s(double video_time_s) const { return scale * video_time_s + offset_s; }
};

Result<LinearTimeMap> estimate_global_offset(const SampledSignal& mocap, const SampledSignal& video,
                                             const GlobalTemporalOptions& options = {});

}  // namespace mvalign
