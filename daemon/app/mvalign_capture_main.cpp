// mvalign-capture: one camera or video published as VideoFrames (see app/capture/capture_session.hpp).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "app/capture/capture_config.hpp"
#include "app/capture/capture_session.hpp"
#include "app/settings_args.hpp"
#include "app/stop_signals.hpp"

namespace {

void usage(std::FILE* out) {
  std::fputs(
      "usage: mvalign-capture --source SPEC [--publish ENDPOINT] [--config FILE] [--set capture.key=value]... [--print-config]\n"
      "  --source SPEC     gst:PIPELINE     any GStreamer pipeline (appsink name=mvalign is added at its end if absent),\n"
      "                                     e.g. gst:\"filesrc location=clip.mp4 ! decodebin\", gst:\"v4l2src ! videoconvert\"\n"
      "                    aravis:CAMERA    a GenICam camera by name (arv-tool-0.8 lists them)\n"
      "                    v4l2:/dev/videoN a V4L2 device (mmap streaming)\n"
      "  --publish EP      bound PUB endpoint of the frames and this process's Status (default tcp://127.0.0.1:5610)\n"
      "  --camera-id NAME  the camera's name in every frame (default cam0)\n"
      "  --jpeg            publish JPEG instead of the source's raw pixels\n"
      "  --scale F         downscale by F in (0, 1] (a preview stream)\n"
      "  --frames N        stop after N frames\n"
      "  --record FILE     also write every frame and status to an MCAP recording\n"
      "  --config FILE     TOML settings (--print-config shows every key and its default)\n"
      "  --set K=V         override one key, e.g. --set capture.aravis.frame_rate_hz=30 (repeatable)\n"
      "Prints a JSON report on stdout at the end. SIGINT / SIGTERM: stop, close the recording, exit 0.\n",
      out);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mvalign;
  SettingsArgs args;
  const std::vector<std::pair<std::string, std::string>> shorthands = {
      {"--source", "capture.source"}, {"--publish", "capture.publish"}, {"--camera-id", "capture.camera_id"},
      {"--scale", "capture.scale"}, {"--frames", "capture.max_frames"}, {"--record", "capture.record"}};
  const auto jpeg = [&](const std::string& a, int*) {
    if (a != "--jpeg") return false;
    args.overrides.push_back("capture.encoding=jpeg");
    return true;
  };
  if (auto done = parse_settings_args(argc, argv, "mvalign-capture", shorthands, jpeg, usage, &args)) return *done;
  if (args.print) return print_settings("mvalign-capture", args, &capture_app::settings_of);
  Result<capture_app::CaptureConfig> config = read_settings(args, &capture_app::settings_of);
  if (!config) {
    std::fprintf(stderr, "mvalign-capture: %s\n", config.status().message().c_str());
    return 2;
  }
  const std::atomic<bool>& stop = stop_on_signals();
  Result<capture_app::CaptureReport> report = capture_app::run_capture(*config, stop);
  if (!report) {
    std::fprintf(stderr, "mvalign-capture: %s\n", report.status().message().c_str());
    return 1;
  }
  std::printf("%s\n", report->to_json().c_str());
  return 0;
}
