#include "usb_device.h"

#include "../protocol/syncbox_protocol.h"
#include "usb_vendor.h"

enum {
  REQ_GET_STATUS = 0, REQ_CLEAR_FEATURE = 1, REQ_SET_FEATURE = 3, REQ_SET_ADDRESS = 5, REQ_GET_DESCRIPTOR = 6,
  REQ_GET_CONFIGURATION = 8, REQ_SET_CONFIGURATION = 9, REQ_GET_INTERFACE = 10, REQ_SET_INTERFACE = 11
};
enum { DESC_DEVICE = 1, DESC_CONFIGURATION = 2, DESC_STRING = 3 };

void usbd_init(usbd* d, const usb_dcd* dcd, usb_vendor* vendor, uint32_t serial) {
  d->dcd = dcd;
  d->vendor = vendor;
  d->serial = serial;
  d->setups = d->stalls = 0;
  if (vendor) vendor->device = d;
  usbd_bus_reset(d);
}

void usbd_bus_reset(usbd* d) {
  d->address = 0;
  d->configuration = 0;
  d->ep0_state = EP0_IDLE;
  d->address_pending = 0;
  d->halted = 0;
  if (d->vendor) usb_vendor_close(d->vendor);
  d->dcd->ep_close_all(d->dcd->ctx);
}

int usbd_configured(const usbd* d) { return d->configuration != 0; }

static void stall(usbd* d) {
  ++d->stalls;
  d->ep0_state = EP0_IDLE;
  d->dcd->stall(d->dcd->ctx, 0x80);
  d->dcd->stall(d->dcd->ctx, 0x00);
}

static void send_in_packet(usbd* d) {
  const uint16_t n = d->in_left < USB_EP0_SIZE ? d->in_left : USB_EP0_SIZE;
  d->dcd->transmit(d->dcd->ctx, 0x80, d->in_data, n);
  d->in_data += n;
  d->in_left = (uint16_t)(d->in_left - n);
  if (d->in_left == 0 && n < USB_EP0_SIZE) d->in_needs_zlp = 0;  // a short packet ends it
}

/* A control read: `n` bytes of `data`, at most what the host asked for. */
static void reply(usbd* d, const uint8_t* data, uint16_t n, uint16_t asked) {
  if (n > asked) n = asked;
  d->in_data = data;
  d->in_left = n;
  d->in_asked = asked;
  d->in_needs_zlp = (n < asked) && (n % USB_EP0_SIZE == 0);  // ends on a packet boundary short of wLength
  d->ep0_state = EP0_DATA_IN;
  send_in_packet(d);
}

static void status_in(usbd* d) {
  d->ep0_state = EP0_STATUS_IN;
  d->dcd->transmit(d->dcd->ctx, 0x80, 0, 0);
}

static int endpoint_known(const usbd* d, uint16_t ep) {
  return (ep & 0x7F) == 0 || (d->configuration && (ep == SB_USB_EP_OUT || ep == SB_USB_EP_IN));
}

static uint8_t halt_bit(uint16_t ep) { return ep == SB_USB_EP_OUT ? 1u : ep == SB_USB_EP_IN ? 2u : 0u; }

static void get_descriptor(usbd* d, uint8_t type, uint8_t index, uint16_t asked) {
  uint16_t n = 0;
  const uint8_t* data = 0;
  if (type == DESC_DEVICE) data = usb_device_descriptor(&n);
  else if (type == DESC_CONFIGURATION && index == 0) data = usb_config_descriptor(&n);
  else if (type == DESC_STRING && (n = usb_string_descriptor(index, d->serial, d->scratch)) != 0) data = d->scratch;
  if (!data) { stall(d); return; }  // device qualifier, other speed: a full-speed-only device has none
  reply(d, data, n, asked);
}

void usbd_setup(usbd* d, const uint8_t s[8]) {
  ++d->setups;
  d->dcd->clear_stall(d->dcd->ctx, 0x80);
  d->dcd->clear_stall(d->dcd->ctx, 0x00);
  d->ep0_state = EP0_IDLE;
  const uint8_t type = s[0], request = s[1];
  const uint16_t value = (uint16_t)(s[2] | (s[3] << 8)), index = (uint16_t)(s[4] | (s[5] << 8)), length = (uint16_t)(s[6] | (s[7] << 8));
  const uint8_t recipient = type & 0x1F;
  if ((type & 0x60) != 0) { stall(d); return; }  // class and vendor requests: the box has none
  if (!(type & 0x80) && length != 0) { stall(d); return; }  // no standard request of ours takes data
  switch (request) {
    case REQ_GET_DESCRIPTOR:
      if (recipient != 0) { stall(d); return; }
      get_descriptor(d, (uint8_t)(value >> 8), (uint8_t)value, length);
      return;
    case REQ_SET_ADDRESS:
      if (recipient != 0 || value > 127) { stall(d); return; }
      d->pending_address = (uint8_t)value;
      d->address_pending = 1;
      status_in(d);
      return;
    case REQ_GET_CONFIGURATION:
      d->scratch[0] = d->configuration;
      reply(d, d->scratch, 1, length);
      return;
    case REQ_SET_CONFIGURATION:
      if (value > 1 || d->address == 0) { stall(d); return; }
      if (d->vendor) usb_vendor_close(d->vendor);
      d->dcd->ep_close_all(d->dcd->ctx);
      d->configuration = (uint8_t)value;
      d->halted = 0;
      if (value == 1 && d->vendor) usb_vendor_open(d->vendor);
      status_in(d);
      return;
    case REQ_GET_INTERFACE:
      if (!d->configuration || index != 0) { stall(d); return; }
      d->scratch[0] = 0;
      reply(d, d->scratch, 1, length);
      return;
    case REQ_SET_INTERFACE:
      if (!d->configuration || index != 0 || value != 0) { stall(d); return; }
      status_in(d);
      return;
    case REQ_GET_STATUS:
      if (recipient == 2 && !endpoint_known(d, index)) { stall(d); return; }
      // device: bus powered, no remote wakeup; endpoint: halted or not
      d->scratch[0] = (uint8_t)(recipient == 2 && (d->halted & halt_bit(index)) ? 1 : 0);
      d->scratch[1] = 0;
      reply(d, d->scratch, 2, length);
      return;
    case REQ_CLEAR_FEATURE:
    case REQ_SET_FEATURE:
      if (recipient != 2 || value != 0 || !endpoint_known(d, index)) { stall(d); return; }  // ENDPOINT_HALT only
      if (request == REQ_SET_FEATURE) {
        d->halted |= halt_bit(index);
        d->dcd->stall(d->dcd->ctx, (uint8_t)index);
      } else {
        d->halted &= (uint8_t)~halt_bit(index);
        d->dcd->clear_stall(d->dcd->ctx, (uint8_t)index);
      }
      status_in(d);
      return;
    default: { stall(d); return; }
  }
}

void usbd_in_done(usbd* d, uint8_t ep) {
  if (ep != 0x80) {
    if (d->vendor && ep == SB_USB_EP_IN) usb_vendor_in_done(d->vendor);
    return;
  }
  if (d->ep0_state == EP0_DATA_IN) {
    if (d->in_left > 0) { send_in_packet(d); return; }
    if (d->in_needs_zlp) {
      d->in_needs_zlp = 0;
      d->dcd->transmit(d->dcd->ctx, 0x80, 0, 0);
      return;
    }
    d->ep0_state = EP0_STATUS_OUT;  // the host's zero-length OUT ends it
    d->dcd->receive(d->dcd->ctx, 0x00);
  } else if (d->ep0_state == EP0_STATUS_IN) {
    d->ep0_state = EP0_IDLE;
    if (d->address_pending) {  // the new address takes effect after the status stage
      d->address_pending = 0;
      d->address = d->pending_address;
      d->dcd->set_address(d->dcd->ctx, d->address);
    }
  }
}

void usbd_out_data(usbd* d, uint8_t ep, const uint8_t* data, uint16_t n) {
  if (ep == 0x00) {
    if (d->ep0_state == EP0_STATUS_OUT) d->ep0_state = EP0_IDLE;
    return;
  }
  if (d->vendor && ep == SB_USB_EP_OUT) usb_vendor_out_data(d->vendor, data, n);
}
