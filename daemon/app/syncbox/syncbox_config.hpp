// mvalign-syncbox's settings: one table (core/settings.hpp) from --config FILE and --set, as
// mvalignd's and mvalign-capture's.
#pragma once

#include <string>
#include <vector>

#include "core/settings.hpp"
#include "io/syncbox/syncbox_link.hpp"

namespace mvalign::syncbox_app {

struct SyncBoxConfig {
  std::string device = "usb";                 // usb[:VID:PID], serial:PATH, tcp:HOST:PORT, unix:PATH
  std::string publish = "tcp://127.0.0.1:5620";
  std::string source = "syncbox";             // the Envelope source
  // "OUTPUT:follow:INPUT:MUL/DIV[:PHASE_S]" (cameras at MUL/DIV x the mocap sync's rate, PHASE_S
  // after its edge) or "OUTPUT:free:RATE_HZ"
  std::vector<std::string> outputs = {"0:follow:0:3/10:0"};
  int led_output = -1;
  double pulse_s = 0.001;
  double ping_interval_s = 0.5, reply_timeout_s = 1.0;
  double reopen_every_s = 1.0;                // a box unplugged is looked for again this often
  double status_period_s = 1.0;
  double max_seconds = 0;                     // stop after this long; 0: at a signal
  Status check() const;
  Result<SyncBoxLinkOptions> link_options() const;  // the link's options from the above
};

SettingsTable settings_of(SyncBoxConfig* c);
// "0:follow:0:3/10:0.001" or "1:free:60"
Result<TriggerOutput> parse_trigger_output(const std::string& spec, double pulse_s);

}  // namespace mvalign::syncbox_app
