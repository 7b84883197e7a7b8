// The libusb link against recorded USB traffic (umockdev): the box enumerated and claimed, the
// link's requests checked byte for byte (umockdev fails a bulk OUT whose bytes differ from the
// recording), the box's answers, edges, garbage, an unplug, a box that answers only garbage, one
// that speaks another protocol version. (A box that stays silent cannot be recorded: umockdev
// fails a transfer it has no record for. The silent box is in syncbox_host_test.)
//
//   syncbox_usb_test script SCENARIO DIR   writes DIR/box.umockdev and DIR/box.ioctl
//   syncbox_usb_test run SCENARIO          the link against it (under umockdev-run); exit 0 = as expected
//   syncbox_usb_test hotplug DIR           (under umockdev-wrapper) no box, then the session's box
//                                          plugged in: libusb's hotplug event ends the wait, the
//                                          session runs; exit 77 when built without libumockdev
// Scenarios: session, garbage, version. The traffic is made with the protocol's own encoder,
// so it is what a box would send; tests/integration/syncbox_usb.sh runs each.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#ifdef MVALIGN_HAVE_UMOCKDEV
#include <umockdev.h>
#endif

#include "io/syncbox/syncbox_link.hpp"
#include "io/transport/publisher.hpp"
#include "protocol/syncbox_protocol.h"

namespace {

using namespace mvalign;
using Bytes = std::vector<std::uint8_t>;

constexpr int kInLength = 4096;  // the link's bulk IN request size (SyncBoxLink::read_some)

std::string hex(const Bytes& b) {
  std::string s;
  char h[3];
  for (std::uint8_t x : b) {
    std::snprintf(h, sizeof h, "%02X", x);
    s += h;
  }
  return s;
}

Bytes frame(std::uint8_t type, std::uint16_t seq, const Bytes& payload = {}) {
  Bytes out(SB_MAX_FRAME);
  out.resize(sb_frame_write(type, seq, payload.data(), static_cast<std::uint8_t>(payload.size()), out.data()));
  return out;
}
Bytes ack(std::uint16_t seq, std::uint8_t type) {
  Bytes p(SB_ACK_BYTES);
  const sb_ack a{type, SB_OK};
  sb_pack_ack(&a, p.data());
  return frame(SB_ACK, seq, p);
}
Bytes hello_reply(std::uint16_t seq, std::uint8_t version) {
  Bytes p(SB_HELLO_REPLY_BYTES);
  const sb_hello_reply h{version, 2, 2, 0, 1'000'000, 0x000100, 0xB0C5};
  sb_pack_hello_reply(&h, p.data());
  return frame(SB_HELLO_REPLY, seq, p);
}
Bytes packed_ping(std::uint32_t id) {
  Bytes p(SB_PING_BYTES);
  const sb_ping ping{id};
  sb_pack_ping(&ping, p.data());
  return p;
}
Bytes configure_payload() {
  Bytes p(SB_OUTPUT_CONFIG_BYTES);
  const sb_output_config c{0, SB_OUTPUT_FOLLOW, 0, 0, 3, 10, 1000, 1000, 0};
  sb_pack_output_config(&c, p.data());
  return p;
}

SyncBoxLinkOptions link_options() {
  SyncBoxLinkOptions o;
  o.outputs.push_back({0, TriggerOutput::Mode::kFollow, 0, 3, 10, 0.001, 0.001});  // = configure_payload()
  o.ping_interval_s = 3600;  // one ping only: every OUT transfer is in the recording
  o.reply_timeout_s = 0.5;
  return o;
}

// ---- the recording --------------------------------------------------------------------------

struct Script {
  std::vector<std::string> lines;
  void out(const Bytes& b) { lines.push_back("USBDEVFS_REAPURBNDELAY 0 3 1 0 0 " + std::to_string(b.size()) + " " + std::to_string(b.size()) + " 0 " + hex(b)); }
  void in(const Bytes& b) { lines.push_back("USBDEVFS_REAPURBNDELAY 0 3 129 0 0 " + std::to_string(kInLength) + " " + std::to_string(b.size()) + " 0 " + hex(b)); }
  void in_gone() { lines.push_back("USBDEVFS_REAPURBNDELAY 0 3 129 -19 0 " + std::to_string(kInLength) + " 0 0 "); }  // -ENODEV: unplugged
};

Bytes edges(std::uint16_t seq, std::uint32_t first_counter, int n) {
  std::vector<sb_edge> e;
  for (int i = 0; i < n; ++i) e.push_back({0, SB_EDGE_RISING, first_counter + static_cast<std::uint32_t>(i), 2'000'000ull + 10'000ull * (first_counter + i)});
  Bytes p(SB_MAX_PAYLOAD);
  const sb_edges_header h{0, static_cast<std::uint8_t>(n)};
  p.resize(sb_pack_edges(&h, e.data(), p.data()));
  return frame(SB_EDGES, seq, p);
}

int write_script(const std::string& scenario, const std::string& dir) {
  Script s;
  s.lines.push_back("USBDEVFS_GET_CAPABILITIES 0 0F000000");
  s.out(frame(SB_HELLO, 0));
  if (scenario == "garbage") {
    s.in({0x42, 0x13, 0x37, 0x00, 0x05, 0x99, 0x00});
    s.in(Bytes(300, 0x5A));  // longer than any frame, without a delimiter
    s.in({0x00});
    s.in_gone();
  } else if (scenario == "version") {
    s.in(hello_reply(0, SB_PROTOCOL_VERSION + 1));
  } else if (scenario == "session") {
    s.in(hello_reply(0, SB_PROTOCOL_VERSION));
    s.out(frame(SB_STOP, 1));
    s.in(ack(1, SB_STOP));
    s.out(frame(SB_CONFIGURE, 2, configure_payload()));
    s.in(ack(2, SB_CONFIGURE));
    s.out(frame(SB_START, 3));
    s.in(ack(3, SB_START));
    s.out(frame(SB_PING, 4, packed_ping(1)));
    Bytes pong(SB_PONG_BYTES);
    const sb_pong p{1, 1'500'000, 1'500'020};
    sb_pack_pong(&p, pong.data());
    s.in(frame(SB_PONG, 4, pong));
    s.in(edges(5, 0, 16));
    Bytes junk = {0x42, 0x13, 0x37, 0x00};  // garbage on the wire, then edges again
    Bytes more = edges(6, 16, 16);
    junk.insert(junk.end(), more.begin(), more.end());
    s.in(junk);
    s.in(edges(8, 40, 4));  // frame 7 lost: 8 edges missing by their counters
    s.in_gone();
  } else {
    std::fprintf(stderr, "unknown scenario %s\n", scenario.c_str());
    return 2;
  }
  std::ofstream(dir + "/box.ioctl") << [&] { std::string all; for (auto& l : s.lines) all += l + "\n"; return all; }();
  // device 18 B + configuration 9 + interface 9 (vendor class, 2 endpoints) + bulk OUT 0x01 + bulk IN 0x81
  const std::string descriptors = "12010002000000400912015B0001000000010902200001010080320904000002FF0000000705010200020007058102000200";
  std::ofstream(dir + "/box.umockdev") << "P: /devices/pci0000:00/0000:00:14.0/usb1/1-1\n"
                                          "N: bus/usb/001/002=" << descriptors << "\n"
                                          "E: BUSNUM=001\nE: DEVNUM=002\nE: DEVNAME=/dev/bus/usb/001/002\nE: DEVTYPE=usb_device\n"
                                          "E: DRIVER=usb\nE: PRODUCT=1209/5b01/100\nE: SUBSYSTEM=usb\nE: MAJOR=189\nE: MINOR=1\n"
                                          "A: busnum=1\nA: devnum=2\nA: speed=480\nA: idVendor=1209\nA: idProduct=5b01\n"
                                          "A: bConfigurationValue=1\nA: bNumInterfaces= 1\nA: bDeviceClass=00\n"
                                          "H: descriptors=" << descriptors << "\n\n"
                                          "P: /devices/pci0000:00/0000:00:14.0/usb1/1-1/1-1:1.0\n"
                                          "E: DEVTYPE=usb_interface\nE: SUBSYSTEM=usb\nE: INTERFACE=255/0/0\n"
                                          "A: bInterfaceClass=ff\nA: bInterfaceNumber=00\nA: bNumEndpoints=02\n";
  return 0;
}

// ---- the link against it --------------------------------------------------------------------

int fail(const std::string& why) {
  std::fprintf(stderr, "FAIL: %s\n", why.c_str());
  return 1;
}

int run(const std::string& scenario) {
  if (auto absent = open_usb_transport("usb:1209:0bad"); absent || absent.status().message().find("no such USB device") == std::string::npos)
    return fail("a box that is not there is named: " + absent.status().message());
  auto t = open_usb_transport("usb");
  if (!t) return fail("open: " + t.status().message());
  SyncBoxLink link(t->get(), link_options(), transport::monotonic_ns, ClockSource::kHostMonotonic);
  const Status started = link.start();
  std::printf("%s: start: %s\n", scenario.c_str(), started ? "ok" : started.message().c_str());
  if (scenario == "garbage") {
    const DecoderCounters& c = link.counters();
    std::printf("garbage: %s\n", c.describe().c_str());
    return !started && started.message().find("usb:1209:5b01") != std::string::npos && c.bad() >= 3 && c.too_long >= 1 && c.frames == 0
               ? 0 : fail("garbage is counted and the start fails naming the box");
  }
  if (scenario == "version")
    return !started && started.message().find("protocol version") != std::string::npos ? 0 : fail("another protocol version is refused");
  if (!started) return fail("the session starts");
  if (link.hello().box_id != 0xB0C5) return fail("the box's id");
  std::vector<SyncEvent> events;
  Status st;
  for (int i = 0; i < 20 && st; ++i) st = link.poll(50, &events);
  const DecoderCounters& c = link.counters();
  std::printf("session: %zu edges, %s; ended: %s\n", events.size(), c.describe().c_str(), st.message().c_str());
  if (events.size() != 36) return fail("36 edges");
  if (events[20].counter != 20 || events[35].counter != 43) return fail("counters");
  if (events[0].host_clock != ClockSource::kHostMonotonic || events[0].host_uncertainty_ns < 0) return fail("host times");
  if (c.bad() != 1 || c.frames_lost != 1 || c.counter_gaps != 8) return fail("garbage and the lost frame counted");
  if (st || st.message().find("usb:1209:5b01") == std::string::npos || st.message().find("NO_DEVICE") == std::string::npos)
    return fail("an unplug ends the session and says where: " + st.message());
  return 0;
}

int hotplug(const std::string& dir) {
#ifdef MVALIGN_HAVE_UMOCKDEV
  UMockdevTestbed* testbed = umockdev_testbed_new();  // empty: no box yet
  std::unique_ptr<DeviceArrival> arrival = watch_arrivals("usb");
  if (!arrival->hotplug()) return fail("libusb has hotplug events (udev) here");
  if (open_usb_transport("usb")) return fail("no box before it is plugged in");
  if (arrival->wait(300)) return fail("no arrival without a box");
  std::stringstream device;
  device << std::ifstream(dir + "/box.umockdev").rdbuf();
  GError* error = nullptr;
  if (!umockdev_testbed_add_from_string(testbed, device.str().c_str(), &error) ||
      !umockdev_testbed_load_ioctl(testbed, "/dev/bus/usb/001/002", (dir + "/box.ioctl").c_str(), &error))
    return fail(std::string("the testbed takes the box: ") + (error ? error->message : "?"));
  const auto plugged = std::chrono::steady_clock::now();
  umockdev_testbed_uevent(testbed, "/sys/devices/pci0000:00/0000:00:14.0/usb1/1-1", "add");
  if (!arrival->wait(5000)) return fail("the box's arrival ends the wait");
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - plugged).count();
  std::printf("hotplug: the box's arrival seen %.1f ms after it was plugged in\n", ms);
  const int rc = run("session");
  g_object_unref(testbed);
  return rc;
#else
  (void)dir;
  std::printf("hotplug: built without libumockdev (libumockdev-dev)\n");
  return 77;
#endif
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 2 ? argv[1] : "";
  if (mode == "script" && argc == 4) return write_script(argv[2], argv[3]);
  if (mode == "run" && argc == 3) return run(argv[2]);
  if (mode == "hotplug" && argc == 3) return hotplug(argv[2]);
  std::fprintf(stderr, "usage: syncbox_usb_test script SCENARIO DIR | run SCENARIO | hotplug DIR\n");
  return 2;
}
