// What carries the sync box's bytes: USB bulk endpoints (libusb), or a byte stream (a serial
// port, a TCP or Unix socket: the box's UART, QEMU's emulated one). The protocol above is the
// same on all, so the link and its tests do not care which.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "core/status.hpp"

namespace mvalign {

class ByteTransport {
 public:
  virtual ~ByteTransport() = default;
  virtual Status write(std::span<const std::uint8_t> bytes, int timeout_ms) = 0;
  // Up to buf.size() bytes that arrive within `timeout_ms`; 0 when none came (not an error).
  // An error means the device or the peer is gone: reopen it.
  virtual Result<std::size_t> read(std::span<std::uint8_t> buf, int timeout_ms) = 0;
  virtual std::string describe() const = 0;
};

// SPEC: usb[:VID:PID]   the box on USB (default SB_USB_VENDOR_ID:SB_USB_PRODUCT_ID, hex)
//       serial:PATH     a serial port (raw, 115200 baud 8N1)
//       tcp:HOST:PORT   a TCP stream (QEMU's -serial tcp:...,server)
//       unix:PATH       a Unix stream socket
Result<std::unique_ptr<ByteTransport>> open_byte_transport(const std::string& spec);
Result<std::unique_ptr<ByteTransport>> open_stream_transport(const std::string& spec);
Result<std::unique_ptr<ByteTransport>> open_usb_transport(const std::string& spec);
// An open stream socket or tty this process already has (inherited, a socketpair); owns it.
std::unique_ptr<ByteTransport> adopt_fd_transport(int fd, std::string name);

// Waits for a box that is not there to come: for usb[:VID:PID] where libusb has hotplug events,
// its arrival ends the wait at once; otherwise (no hotplug, a serial port, a socket) the wait
// runs its full time and the owner simply tries again.
class DeviceArrival {
 public:
  virtual ~DeviceArrival() = default;
  // True when the device arrived within `timeout_ms` (then open it).
  virtual bool wait(int timeout_ms) = 0;
  virtual bool hotplug() const = 0;  // arrivals are events, not only the retry timer
};
std::unique_ptr<DeviceArrival> watch_arrivals(const std::string& spec);
std::unique_ptr<DeviceArrival> watch_usb_arrivals(const std::string& spec);  // nullptr: no hotplug here

}  // namespace mvalign
