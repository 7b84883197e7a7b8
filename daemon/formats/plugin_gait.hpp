// Joint centres from a Vicon Plug-in-Gait (full body) marker set.
//
//   hip      Harrington et al. 2007 (J Biomech 40:595) regression in the pelvis frame from
//            pelvis width PW (ASIS-ASIS) and depth PD (ASIS-PSIS midpoints), in mm:
//            anterior -0.24 PD - 9.9, lateral +-(0.33 PW + 7.3), superior -0.30 PW - 10.9.
//            They report a mean error of about 1 cm against MRI, the best of the published
//            regressions.
//   knee     PiG's chord construction: in the plane of hip centre, thigh wand (THI) and knee
//            marker (KNE), the point at knee_width/2 + marker radius from KNE seen from the hip
//            centre at a right angle.
//   ankle    the same chord with knee centre, tibia wand (TIB), ankle marker (ANK), ankle width.
//   shoulder SHO moved down the thorax axis by shoulder offset + marker radius.
//   wrist    midpoint of the wrist bar (WRA, WRB).
//   elbow    chord with shoulder centre, wrist centre (as the plane's third point), elbow marker
//            (ELB), elbow width.
//   head     centre of the four head markers; neck: midpoint of C7 and CLAV.
// Without measured subject widths the defaults below stand in, so knee, ankle and elbow centres
// carry 1-2 cm of error. Bone lengths vary with skin-marker motion: on the real tennis serve
// (tests/integration/real_data_test.cpp) the robust spread (1.48 MAD) of each long bone is
// 4.5-11.4 mm and the standard deviation 6-13 mm, no more than the raw marker distances across
// the same joints vary (SHO-ELB: 20-23 mm): what remains is skin-marker artefact.
#pragma once

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

struct PluginGaitOptions {
  double marker_radius_m = 0.007;    // 14 mm markers
  double knee_width_m = 0.100;
  double ankle_width_m = 0.070;
  double elbow_width_m = 0.070;
  double shoulder_offset_m = 0.040;
  Status check() const;
};

// True when the marker names include a Plug-in-Gait set (after any "Subject:" prefix).
bool has_plugin_gait_markers(const MarkerSequence& markers);

Result<MocapSequence> plugin_gait_joints(const MarkerSequence& markers, const PluginGaitOptions& options = {});

// Canonical joints from labelled points: joint names first (TRC/CSV of joint centres), then the
// Plug-in-Gait model. Errors name what is missing.
Result<MocapSequence> markers_to_mocap(const MarkerSequence& markers, const PluginGaitOptions& options = {});

}  // namespace mvalign
