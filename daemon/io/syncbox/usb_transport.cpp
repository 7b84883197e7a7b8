// The sync box on USB: libusb, by vendor and product id, interface 0 with one bulk endpoint
// each way. A box unplugged shows as an error from read or write (LIBUSB_ERROR_NO_DEVICE):
// the link's owner reopens it, which waits until the box is back.
#include <libusb-1.0/libusb.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "io/syncbox/byte_transport.hpp"
#include "protocol/syncbox_protocol.h"

namespace mvalign {
namespace {

Status usb_error(const std::string& where, const char* what, int rc) {
  return {ErrorCode::kIo, where + ": " + what + ": " + libusb_error_name(rc)};
}

class UsbTransport final : public ByteTransport {
 public:
  UsbTransport(libusb_context* ctx, libusb_device_handle* h, std::string name) : ctx_(ctx), handle_(h), name_(std::move(name)) {}
  ~UsbTransport() override {
    libusb_release_interface(handle_, 0);
    libusb_close(handle_);
    libusb_exit(ctx_);
  }

  Status write(std::span<const std::uint8_t> bytes, int timeout_ms) override {
    std::size_t done = 0;
    while (done < bytes.size()) {
      int sent = 0;
      const int rc = libusb_bulk_transfer(handle_, SB_USB_EP_OUT, const_cast<std::uint8_t*>(bytes.data() + done),
                                          static_cast<int>(bytes.size() - done), &sent, static_cast<unsigned>(timeout_ms));
      done += static_cast<std::size_t>(sent);
      if (rc == LIBUSB_ERROR_TIMEOUT && done < bytes.size())
        return {ErrorCode::kIo, name_ + ": bulk OUT timed out after " + std::to_string(timeout_ms) + " ms"};
      if (rc != 0 && rc != LIBUSB_ERROR_TIMEOUT) return usb_error(name_, "bulk OUT", rc);
    }
    return Status::ok();
  }

  Result<std::size_t> read(std::span<std::uint8_t> buf, int timeout_ms) override {
    int got = 0;
    const int rc = libusb_bulk_transfer(handle_, SB_USB_EP_IN, buf.data(), static_cast<int>(buf.size()), &got,
                                        static_cast<unsigned>(timeout_ms > 0 ? timeout_ms : 1));
    if (rc == 0 || rc == LIBUSB_ERROR_TIMEOUT) return static_cast<std::size_t>(got);
    return usb_error(name_, "bulk IN", rc);
  }

  std::string describe() const override { return name_; }

 private:
  libusb_context* ctx_;
  libusb_device_handle* handle_;
  std::string name_;
};

struct UsbId {
  unsigned vid = SB_USB_VENDOR_ID, pid = SB_USB_PRODUCT_ID;
  std::string name;  // usb:VID:PID
};

Result<UsbId> parse_usb_spec(const std::string& spec) {
  UsbId id;
  if (spec != "usb" && std::sscanf(spec.c_str(), "usb:%x:%x", &id.vid, &id.pid) != 2)
    return invalid_argument("sync box '" + spec + "': expected usb or usb:VID:PID (hex)");
  char name[64];
  std::snprintf(name, sizeof name, "usb:%04x:%04x", id.vid, id.pid);
  id.name = name;
  return id;
}

// libusb's hotplug: a callback on the arrival of VID:PID, run from inside handle_events.
class UsbArrival final : public DeviceArrival {
 public:
  explicit UsbArrival(libusb_context* ctx) : ctx_(ctx) {}
  ~UsbArrival() override {
    if (registered_) libusb_hotplug_deregister_callback(ctx_, handle_);
    libusb_exit(ctx_);
  }
  bool start(const UsbId& id) {
    registered_ = libusb_hotplug_register_callback(ctx_, LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED, static_cast<libusb_hotplug_flag>(0),
                                                   static_cast<int>(id.vid), static_cast<int>(id.pid), LIBUSB_HOTPLUG_MATCH_ANY,
                                                   &UsbArrival::on_arrival, this, &handle_) == 0;
    return registered_;
  }
  static int LIBUSB_CALL on_arrival(libusb_context*, libusb_device*, libusb_hotplug_event, void* self) {
    static_cast<UsbArrival*>(self)->arrived_ = 1;
    return 0;  // stay registered
  }
  bool wait(int timeout_ms) override {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (auto now = std::chrono::steady_clock::now(); !arrived_ && now < end; now = std::chrono::steady_clock::now()) {
      const auto left_us = std::chrono::duration_cast<std::chrono::microseconds>(end - now).count();
      timeval tv{0, static_cast<suseconds_t>(std::min<long long>(left_us, 100'000))};
      libusb_handle_events_timeout_completed(ctx_, &tv, &arrived_);
    }
    const bool arrived = arrived_ != 0;
    arrived_ = 0;
    return arrived;
  }
  bool hotplug() const override { return true; }

 private:
  libusb_context* ctx_;
  libusb_hotplug_callback_handle handle_ = 0;
  bool registered_ = false;
  int arrived_ = 0;
};

}  // namespace

std::unique_ptr<DeviceArrival> watch_usb_arrivals(const std::string& spec) {
  Result<UsbId> id = parse_usb_spec(spec);
  if (!id || !libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG)) return nullptr;
  libusb_context* ctx = nullptr;
  if (libusb_init(&ctx) != 0) return nullptr;
  auto watch = std::make_unique<UsbArrival>(ctx);
  if (!watch->start(*id)) return nullptr;
  return watch;
}

Result<std::unique_ptr<ByteTransport>> open_usb_transport(const std::string& spec) {
  Result<UsbId> id = parse_usb_spec(spec);
  if (!id) return id.status();
  const unsigned vid = id->vid, pid = id->pid;
  const char* name = id->name.c_str();
  libusb_context* ctx = nullptr;
  if (const int rc = libusb_init(&ctx); rc != 0) return usb_error(name, "libusb_init", rc);
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx, &list);
  libusb_device_handle* handle = nullptr;
  int open_rc = LIBUSB_ERROR_NOT_FOUND;
  for (ssize_t i = 0; i < n && !handle; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) != 0 || d.idVendor != vid || d.idProduct != pid) continue;
    open_rc = libusb_open(list[i], &handle);
  }
  if (list) libusb_free_device_list(list, 1);
  if (!handle) {
    libusb_exit(ctx);
    if (open_rc == LIBUSB_ERROR_NOT_FOUND) return Status{ErrorCode::kNotFound, std::string(name) + ": no such USB device (is the box plugged in?)"};
    return usb_error(name, "open", open_rc);
  }
  int rc = libusb_claim_interface(handle, 0);
  if (rc == LIBUSB_ERROR_BUSY && libusb_kernel_driver_active(handle, 0) == 1) {  // a kernel driver holds it: take it over
    libusb_detach_kernel_driver(handle, 0);
    rc = libusb_claim_interface(handle, 0);
  }
  if (rc != 0) {
    libusb_close(handle);
    libusb_exit(ctx);
    return usb_error(name, "claim interface 0", rc);
  }
  return std::unique_ptr<ByteTransport>(new UsbTransport(ctx, handle, name));
}

}  // namespace mvalign
