// The sync box on USB: libusb, by vendor and product id, interface 0 with one bulk endpoint
// each way. A box unplugged shows as an error from read or write (LIBUSB_ERROR_NO_DEVICE):
// the link's owner reopens it, which waits until the box is back.
#include <libusb-1.0/libusb.h>

#include <cstdio>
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

}  // namespace

Result<std::unique_ptr<ByteTransport>> open_usb_transport(const std::string& spec) {
  unsigned vid = SB_USB_VENDOR_ID, pid = SB_USB_PRODUCT_ID;
  if (spec != "usb" && std::sscanf(spec.c_str(), "usb:%x:%x", &vid, &pid) != 2)
    return invalid_argument("sync box '" + spec + "': expected usb or usb:VID:PID (hex)");
  char name[64];
  std::snprintf(name, sizeof name, "usb:%04x:%04x", vid, pid);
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
