// mvalign: the command-line tool on recorded files.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "app/align_command.hpp"
#include "app/inspect.hpp"

namespace {

void usage(std::FILE* out) {
  std::fputs(
      "usage: mvalign <command> [options]\n"
      "\n"
      "commands:\n"
      "  inspect FILE...        say what each file holds: kind, rate, frames, duration, joints\n"
      "                         or markers, gaps, units (C3D, BVH, TRC, CSV, OpenPose JSON or\n"
      "                         folder, keypoints CSV, calibrations, .mva wire messages);\n"
      "                         'mvalign inspect' alone lists its options\n"
      "  inspect --sample [DIR] write the built-in sample session and inspect it\n"
      "  align --mocap FILE --keypoints PATH --out DIR [...]\n"
      "                         align mocap to video joints ('mvalign align' alone lists options)\n"
      "  eval --truth FILE DIR  errors of an alignment against ground truth (paper Table 1 layout)\n"
      "  overlay --alignment DIR --video FILE --out FILE\n"
      "                         draw an alignment (offline or a live session's) on its video\n"
      "  triangulate --calibration FILE --view CAMERA=PATH ... --rate HZ --out FILE.trc\n"
      "                         3D joints from the 2D joints of synchronised calibrated cameras\n"
      "  sample DIR             write the built-in sample session (with ground truth)\n"
      "  help                   this text\n",
      out);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    usage(stdout);
    return 0;
  }
  if (cmd == "inspect") return mvalign::app::run_inspect(args);
  if (cmd == "align") return mvalign::app::run_align(args);
  if (cmd == "eval") return mvalign::app::run_eval(args);
  if (cmd == "sample") return mvalign::app::run_sample(args);
  if (cmd == "overlay") return mvalign::app::run_overlay(args);
  if (cmd == "triangulate") return mvalign::app::run_triangulate(args);
  std::fprintf(stderr, "mvalign: unknown command '%s'\n\n", cmd.c_str());
  usage(stderr);
  return 2;
}
