/* The vendor class: the protocol's bytes over a bulk OUT and a bulk IN endpoint. OUT packets go
 * to `on_rx` as they come; bytes written are sent in 64-byte packets, and a transfer that ends
 * on a packet boundary gets a zero-length packet, so that a host's read of any size returns. */
#ifndef SB_USB_VENDOR_H
#define SB_USB_VENDOR_H
#include <stddef.h>
#include <stdint.h>

#include "usb_device.h"

#ifdef __cplusplus
extern "C" {
#endif

#define USB_VENDOR_TX_BYTES 2048 /* a power of two */

typedef struct usb_vendor {
  usbd* device;
  void (*on_rx)(void* ctx, const uint8_t* data, uint16_t n);
  void* rx_ctx;
  uint8_t tx[USB_VENDOR_TX_BYTES];
  volatile uint32_t tx_head, tx_tail;
  uint8_t packet[USB_BULK_SIZE];
  int in_busy;
  uint16_t last_packet; /* size of the last IN packet sent (a full one wants a ZLP after it) */
  int open;
} usb_vendor;

void usb_vendor_init(usb_vendor* v, void (*on_rx)(void* ctx, const uint8_t* data, uint16_t n), void* ctx);
/* Main loop: queues what fits of `bytes` for the host; returns how many were taken. */
size_t usb_vendor_write(usb_vendor* v, const uint8_t* bytes, size_t n);
size_t usb_vendor_room(const usb_vendor* v);
/* Main loop: starts an IN packet when the endpoint is idle and there is something to send. */
void usb_vendor_flush(usb_vendor* v);

/* From the device core. */
void usb_vendor_open(usb_vendor* v);
void usb_vendor_close(usb_vendor* v);
void usb_vendor_in_done(usb_vendor* v);
void usb_vendor_out_data(usb_vendor* v, const uint8_t* data, uint16_t n);

#ifdef __cplusplus
}
#endif
#endif
