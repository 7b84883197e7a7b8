// mvalign-syncbox: the sync box's edges published as SyncEvents (see app/syncbox/syncbox_session.hpp).
#include <cstdio>
#include <string>
#include <vector>

#include "app/settings_args.hpp"
#include "app/stop_signals.hpp"
#include "app/syncbox/syncbox_config.hpp"
#include "app/syncbox/syncbox_session.hpp"

namespace {

void usage(std::FILE* out) {
  std::fputs(
      "usage: mvalign-syncbox [--device SPEC] [--publish ENDPOINT] [--output SPEC]... [--config FILE] [--set syncbox.key=value]... [--print-config]\n"
      "  --device SPEC     usb[:VID:PID]  the box on USB (default 1209:5b01)\n"
      "                    serial:PATH    its UART;  tcp:HOST:PORT / unix:PATH  a stream (QEMU's emulated UART)\n"
      "  --publish EP      bound PUB endpoint of the SyncEvents and this process's Status (default tcp://127.0.0.1:5620)\n"
      "  --output SPEC     a trigger output, OUTPUT:follow:INPUT:MUL/DIV[:PHASE_S] (e.g. 0:follow:0:3/10:0.001: cameras at\n"
      "                    30 fps from a 100 Hz mocap sync on input 0, 1 ms after its edge) or OUTPUT:free:RATE_HZ (repeatable;\n"
      "                    replaces the default 0:follow:0:3/10:0)\n"
      "  --led OUTPUT      the LED shows the frame code of this output\n"
      "  --seconds S       stop after S seconds\n"
      "A box that is absent or unplugged is looked for again every syncbox.reopen_every_s. Prints a JSON report on\n"
      "stdout at the end. SIGINT / SIGTERM: stop the box, exit 0.\n",
      out);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mvalign;
  SettingsArgs args;
  std::vector<std::string> outputs;
  const std::vector<std::pair<std::string, std::string>> shorthands = {
      {"--device", "syncbox.device"}, {"--publish", "syncbox.publish"}, {"--led", "syncbox.led_output"}, {"--seconds", "syncbox.max_seconds"}};
  const auto output = [&](const std::string& a, int* i) {
    if (a != "--output" || *i + 1 >= argc) return false;
    outputs.push_back(argv[++*i]);
    return true;
  };
  if (auto done = parse_settings_args(argc, argv, "mvalign-syncbox", shorthands, output, usage, &args)) return *done;
  if (!outputs.empty()) {  // --output replaces the default list
    std::string list = "syncbox.outputs=[";
    for (std::size_t i = 0; i < outputs.size(); ++i) list += (i ? ",\"" : "\"") + outputs[i] + "\"";
    args.overrides.push_back(list + "]");
  }
  if (args.print) return print_settings("mvalign-syncbox", args, &syncbox_app::settings_of);
  Result<syncbox_app::SyncBoxConfig> config = read_settings(args, &syncbox_app::settings_of);
  if (!config) {
    std::fprintf(stderr, "mvalign-syncbox: %s\n", config.status().message().c_str());
    return 2;
  }
  const std::atomic<bool>& stop = stop_on_signals();
  Result<syncbox_app::SyncBoxReport> report = syncbox_app::run_syncbox(*config, stop);
  if (!report) {
    std::fprintf(stderr, "mvalign-syncbox: %s\n", report.status().message().c_str());
    return 1;
  }
  std::printf("%s\n", report->to_json().c_str());
  return 0;
}
