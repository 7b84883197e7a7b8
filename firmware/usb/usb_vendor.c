#include "usb_vendor.h"

#include "../protocol/syncbox_protocol.h"

void usb_vendor_init(usb_vendor* v, void (*on_rx)(void* ctx, const uint8_t* data, uint16_t n), void* ctx) {
  v->device = 0;
  v->on_rx = on_rx;
  v->rx_ctx = ctx;
  v->tx_head = v->tx_tail = 0;
  v->in_busy = 0;
  v->last_packet = 0;
  v->open = 0;
}

size_t usb_vendor_room(const usb_vendor* v) { return USB_VENDOR_TX_BYTES - (v->tx_head - v->tx_tail); }

size_t usb_vendor_write(usb_vendor* v, const uint8_t* bytes, size_t n) {
  if (!v->open) return 0;
  const size_t room = usb_vendor_room(v);
  if (n > room) n = room;
  for (size_t i = 0; i < n; ++i) v->tx[(v->tx_head + i) & (USB_VENDOR_TX_BYTES - 1)] = bytes[i];
  v->tx_head += (uint32_t)n;
  return n;
}

static void send_next(usb_vendor* v) {
  const uint32_t waiting = v->tx_head - v->tx_tail;
  if (waiting == 0) {
    if (v->last_packet == USB_BULK_SIZE) {  // the transfer ended on a packet boundary: end it
      v->in_busy = 1;
      v->last_packet = 0;
      v->device->dcd->transmit(v->device->dcd->ctx, SB_USB_EP_IN, v->packet, 0);
    }
    return;
  }
  const uint16_t n = (uint16_t)(waiting < USB_BULK_SIZE ? waiting : USB_BULK_SIZE);
  for (uint16_t i = 0; i < n; ++i) v->packet[i] = v->tx[(v->tx_tail + i) & (USB_VENDOR_TX_BYTES - 1)];
  v->tx_tail += n;
  v->in_busy = 1;
  v->last_packet = n;
  v->device->dcd->transmit(v->device->dcd->ctx, SB_USB_EP_IN, v->packet, n);
}

void usb_vendor_flush(usb_vendor* v) {
  if (v->open && !v->in_busy) send_next(v);
}

void usb_vendor_open(usb_vendor* v) {
  const usb_dcd* dcd = v->device->dcd;
  dcd->ep_open(dcd->ctx, SB_USB_EP_OUT, USB_EP_BULK, USB_BULK_SIZE);
  dcd->ep_open(dcd->ctx, SB_USB_EP_IN, USB_EP_BULK, USB_BULK_SIZE);
  v->tx_head = v->tx_tail = 0;
  v->in_busy = 0;
  v->last_packet = 0;
  v->open = 1;
  dcd->receive(dcd->ctx, SB_USB_EP_OUT);
}

void usb_vendor_close(usb_vendor* v) {
  v->open = 0;
  v->in_busy = 0;
}

void usb_vendor_in_done(usb_vendor* v) {
  v->in_busy = 0;
  send_next(v);
}

void usb_vendor_out_data(usb_vendor* v, const uint8_t* data, uint16_t n) {
  if (n && v->on_rx) v->on_rx(v->rx_ctx, data, n);
  v->device->dcd->receive(v->device->dcd->ctx, SB_USB_EP_OUT);
}
