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

}  // namespace mvalign
