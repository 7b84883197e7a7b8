#include "app/syncbox/syncbox_config.hpp"

#include <cstdlib>
#include <sstream>


namespace mvalign::syncbox_app {
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream in(s);
  for (std::string p; std::getline(in, p, sep);) parts.push_back(p);
  return parts;
}

bool to_number(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return !s.empty() && end && *end == '\0';
}

}  // namespace

Result<TriggerOutput> parse_trigger_output(const std::string& spec, double pulse_s) {
  const auto bad = [&](const std::string& why) {
    return invalid_argument("syncbox.outputs '" + spec + "': " + why + " (expected OUTPUT:follow:INPUT:MUL/DIV[:PHASE_S] or OUTPUT:free:RATE_HZ)");
  };
  const std::vector<std::string> p = split(spec, ':');
  double output = 0, input = 0, rate = 0, phase = 0;
  if (p.size() < 3 || !to_number(p[0], &output) || output < 0 || output > 255 || output != static_cast<int>(output)) return bad("no output number");
  TriggerOutput o;
  o.output = static_cast<int>(output);
  o.pulse_s = pulse_s;
  if (p[1] == "free") {
    if (p.size() != 3 || !to_number(p[2], &rate) || !(rate > 0)) return bad("a free output needs a rate > 0");
    o.mode = TriggerOutput::Mode::kFree;
    o.rate_hz = rate;
    return o;
  }
  if (p[1] != "follow") return bad("mode must be follow or free");
  if (p.size() < 4 || p.size() > 5 || !to_number(p[2], &input) || input < 0 || input != static_cast<int>(input)) return bad("no input number");
  const std::vector<std::string> ratio = split(p[3], '/');
  double mul = 0, div = 0;
  if (ratio.size() != 2 || !to_number(ratio[0], &mul) || !to_number(ratio[1], &div) || mul < 1 || div < 1 || mul > 65535 || div > 65535 ||
      mul != static_cast<int>(mul) || div != static_cast<int>(div))
    return bad("MUL/DIV must be whole numbers 1..65535");
  if (p.size() == 5 && !to_number(p[4], &phase)) return bad("PHASE_S is not a number");
  o.mode = TriggerOutput::Mode::kFollow;
  o.input = static_cast<int>(input);
  o.mul = static_cast<int>(mul);
  o.div = static_cast<int>(div);
  o.phase_s = phase;
  return o;
}

Status SyncBoxConfig::check() const {
  if (device.empty()) return invalid_argument("syncbox.device is empty: give usb, serial:PATH, tcp:HOST:PORT or unix:PATH");
  if (publish.empty()) return invalid_argument("syncbox.publish is empty");
  if (!(pulse_s > 0)) return invalid_argument("syncbox.pulse_s must be > 0");
  if (!(reopen_every_s > 0 && status_period_s > 0) || max_seconds < 0) return invalid_argument("syncbox periods must be positive");
  return link_options().status();
}

Result<SyncBoxLinkOptions> SyncBoxConfig::link_options() const {
  SyncBoxLinkOptions link;
  for (const std::string& spec : outputs) {
    Result<TriggerOutput> o = parse_trigger_output(spec, pulse_s);
    if (!o) return o.status();
    link.outputs.push_back(*o);
  }
  link.led_output = led_output;
  link.ping_interval_s = ping_interval_s;
  link.reply_timeout_s = reply_timeout_s;
  MVALIGN_RETURN_IF_ERROR(link.check());
  return link;
}

SettingsTable settings_of(SyncBoxConfig* c) {
  SettingsTable t;
  t.add("syncbox.device", &c->device, "usb[:VID:PID] (hex), serial:PATH, tcp:HOST:PORT (QEMU's UART), unix:PATH");
  t.add("syncbox.publish", &c->publish, "bound PUB endpoint of the SyncEvent stream (and this process's Status)");
  t.add("syncbox.source", &c->source, "the Envelope source of every message");
  t.add("syncbox.outputs", &c->outputs, "trigger outputs: \"OUTPUT:follow:INPUT:MUL/DIV[:PHASE_S]\" or \"OUTPUT:free:RATE_HZ\"");
  t.add("syncbox.led_output", &c->led_output, "the LED shows the frame code of this output (-1: off)");
  t.add("syncbox.pulse_s", &c->pulse_s, "trigger pulse high time", "s");
  t.add("syncbox.ping_interval_s", &c->ping_interval_s, "clock-sync round trips this often", "s");
  t.add("syncbox.reply_timeout_s", &c->reply_timeout_s, "a request the box does not answer within this fails", "s");
  t.add("syncbox.reopen_every_s", &c->reopen_every_s, "a box unplugged or not found is looked for again this often", "s");
  t.add("syncbox.status_period_s", &c->status_period_s, "Status messages this often", "s");
  t.add("syncbox.max_seconds", &c->max_seconds, "stop after this long (0: at SIGINT / SIGTERM)", "s");
  return t;
}


}  // namespace mvalign::syncbox_app
