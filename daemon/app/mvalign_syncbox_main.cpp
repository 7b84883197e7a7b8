// mvalign-syncbox: the sync box's edges published as SyncEvents (see app/syncbox/syncbox_session.hpp).
#include <cstdio>
#include <string>
#include <vector>

#include "app/stop_signals.hpp"
#include "app/syncbox/syncbox_config.hpp"
#include "app/syncbox/syncbox_session.hpp"
#include "formats/settings_file.hpp"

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
  std::string config_path;
  std::vector<std::string> overrides, outputs;
  bool print = false;
  const std::vector<std::pair<std::string, std::string>> shorthands = {
      {"--device", "syncbox.device"}, {"--publish", "syncbox.publish"}, {"--led", "syncbox.led_output"}, {"--seconds", "syncbox.max_seconds"}};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    bool taken = false;
    for (const auto& [flag, key] : shorthands)
      if (a == flag && i + 1 < argc) {
        overrides.push_back(key + "=" + argv[++i]);
        taken = true;
      }
    if (taken) continue;
    if ((a == "--config" || a == "--set") && i + 1 < argc) {
      (a == "--config" ? config_path : overrides.emplace_back()) = argv[++i];
    } else if (a == "--output" && i + 1 < argc) {
      outputs.push_back(argv[++i]);
    } else if (a == "--print-config") {
      print = true;
    } else if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "mvalign-syncbox: unknown or incomplete argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }
  if (!outputs.empty()) {
    std::string list = "syncbox.outputs=[";
    for (std::size_t i = 0; i < outputs.size(); ++i) list += (i ? ",\"" : "\"") + outputs[i] + "\"";
    overrides.push_back(list + "]");
  }
  if (print) {
    syncbox_app::SyncBoxConfig c;
    SettingsTable t = syncbox_app::settings_of(&c);
    if (Status st = apply_settings(t, config_path, overrides); !st) {
      std::fprintf(stderr, "mvalign-syncbox: %s\n", st.message().c_str());
      return 2;
    }
    std::fputs(t.describe("mvalign-syncbox settings").c_str(), stdout);
    return 0;
  }
  Result<syncbox_app::SyncBoxConfig> config = syncbox_app::read_syncbox_config(config_path, overrides);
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
