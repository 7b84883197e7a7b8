// `mvalign-sim synth`: a session of any pairing written as files (session_files.hpp).
#pragma once

#include <string>
#include <vector>

#include "core/command_line.hpp"
#include "core/status.hpp"
#include "sim/session/session.hpp"

namespace mvalign::sim {

// Session options from the command line (shared by synth and replay); sets args->error on a bad value.
SessionOptions session_options_from(Args* args);
inline const std::vector<std::string> kSessionOptionNames = {
    "pairing", "mistake", "mistake-by", "duration", "repeat", "fps", "seed", "detector", "width", "height", "focal", "pan", "zoom", "bump-at", "bump-deg",
    "drift-ppm", "jitter-ms", "drop", "duplicate", "amplitude", "stature", "tempo", "tempo-variation", "video-start", "mocap-start", "azimuth",
    "mocap", "video-mocap"};
inline constexpr const char* kSessionOptionsHelp =
    "  --pairing simultaneous|intra|inter   who the camera sees (default simultaneous)\n"
    "  --mistake none|repeat|skip            one repetition of cloud hands added or left out\n"
    "  --mistake-by mocap|video              who makes it (default mocap, as in paper Fig. 6)\n"
    "  --duration S                          the routine at tempo 1 [s] (default 300)\n"
    "  --repeat N                            the routine N times, walking back to the start between (default 1)\n"
    "  --fps R                               video rate (default 30; 29.97, 50, 60 ...)\n"
    "  --seed N                              (default 1)\n"
    "  --detector cpm|simple                 CPM-like (paper Table 1) or 4 px Gaussian\n"
    "  --width W --height H --focal F        camera [px] (default 1920 1080 1500)\n"
    "  --azimuth DEG                         camera position around the performer (default 0: in front)\n"
    "  --pan DEG --zoom FRACTION             slow pan and zoom during the take\n"
    "  --bump-at S --bump-deg DEG            the tripod moved: from S on, DEG further round the performer\n"
    "  --drift-ppm P --jitter-ms J           video clock drift and timestamp jitter\n"
    "  --drop P --duplicate P                frames lost or delivered twice (probability)\n"
    "  --video-start S                       first video frame on the video performer's timeline [s]\n"
    "  --mocap-start S                       simultaneous: the mocap starts S s after the video (default 0)\n"
    "  --amplitude A --stature M --tempo T   the mocap performer (1 master, 0.6 beginner; 1.70 m; 1)\n"
    "  --tempo-variation V                   each performer's tempo swings within +-V of its mean, over\n"
    "                                        20-90 s (default 0.12; at most 0.8)\n"
    "  --mocap F1[,F2...]                    recorded mocap (C3D, BVH, TRC, CSV) instead of the Taiji\n"
    "                                        performer; several files are chained as one routine\n"
    "  --video-mocap F1[,F2...]              the video performer's files (intra/inter): the same clips\n";

int run_synth(const std::vector<std::string>& argv);

}  // namespace mvalign::sim
