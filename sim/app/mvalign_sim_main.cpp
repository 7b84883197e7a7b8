// mvalign-sim: synthetic Taiji sessions with ground truth, and replay of sessions over ZeroMQ.
#include <cstdio>
#include <string>
#include <vector>

#include "sim/app/replay_command.hpp"
#include "sim/app/synth_command.hpp"

namespace {

void usage(std::FILE* out) {
  std::fputs(
      "usage: mvalign-sim <command> [options]\n"
      "\n"
      "commands:\n"
      "  synth --out DIR [...]   write a session (mocap, keypoints, camera, ground truth,\n"
      "                          recording, optionally rendered video) as files\n"
      "  replay [SESSION.mcap]   publish a recording or a synthesised session over ZeroMQ at\n"
      "                          real time, N x, or as fast as the receiver takes it, with faults\n"
      "  help                    this text\n"
      "\n"
      "'mvalign-sim <command>' alone lists its options.\n",
      out);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    usage(stdout);
    return 0;
  }
  if (cmd == "synth") return mvalign::sim::run_synth(args);
  if (cmd == "replay") return mvalign::sim::run_replay(args);
  std::fprintf(stderr, "mvalign-sim: unknown command '%s'\n\n", cmd.c_str());
  usage(stderr);
  return 2;
}
