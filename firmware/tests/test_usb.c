/* The USB device stack against a fake controller: enumeration as a host does it, the control
 * pipe's packets and zero-length packets, requests it must refuse, the vendor class's bulk
 * endpoints both ways. */
#include <string.h>

#include "../protocol/syncbox_protocol.h"
#include "../usb/usb_device.h"
#include "../usb/usb_vendor.h"
#include "sb_test.h"

typedef struct {
  uint8_t address;
  int opened[2], closes, stalled_ep0, armed_out1, armed_ep0;
  uint8_t halted_in;
  /* what went IN: per endpoint, the packets' bytes joined and their sizes */
  uint8_t ep0_in[512];
  uint16_t ep0_in_n, ep0_packets[16], ep0_packet_count;
  uint8_t bulk_in[4096];
  uint32_t bulk_in_n, bulk_packets, bulk_zlps;
  int in_pending; /* a packet waits for the host to take it */
} fake_usb;

static void f_set_address(void* c, uint8_t a) { ((fake_usb*)c)->address = a; }
static void f_open(void* c, uint8_t ep, uint8_t type, uint16_t size) {
  fake_usb* f = c;
  CHECK_EQ(type, USB_EP_BULK);
  CHECK_EQ(size, 64);
  f->opened[ep == SB_USB_EP_IN] = 1;
}
static void f_close_all(void* c) {
  fake_usb* f = c;
  f->opened[0] = f->opened[1] = 0;
  ++f->closes;
}
static void f_transmit(void* c, uint8_t ep, const uint8_t* data, uint16_t n) {
  fake_usb* f = c;
  CHECK(n <= 64);
  f->in_pending = 1;
  if (ep == 0x80) {
    memcpy(f->ep0_in + f->ep0_in_n, data, n);
    f->ep0_in_n = (uint16_t)(f->ep0_in_n + n);
    if (f->ep0_packet_count < 16) f->ep0_packets[f->ep0_packet_count++] = n;
  } else {
    CHECK_EQ(ep, SB_USB_EP_IN);
    memcpy(f->bulk_in + f->bulk_in_n, data, n);
    f->bulk_in_n += n;
    ++f->bulk_packets;
    f->bulk_zlps += n == 0;
  }
}
static void f_receive(void* c, uint8_t ep) {
  fake_usb* f = c;
  if (ep == SB_USB_EP_OUT) ++f->armed_out1;
  else ++f->armed_ep0;
}
static void f_stall(void* c, uint8_t ep) {
  fake_usb* f = c;
  if ((ep & 0x7F) == 0) f->stalled_ep0 = 1;
  if (ep == SB_USB_EP_IN) f->halted_in = 1;
}
static void f_clear(void* c, uint8_t ep) {
  fake_usb* f = c;
  if ((ep & 0x7F) == 0) f->stalled_ep0 = 0;
  if (ep == SB_USB_EP_IN) f->halted_in = 0;
}

static fake_usb fake;
static usb_dcd dcd = {&fake, f_set_address, f_open, f_close_all, f_transmit, f_receive, f_stall, f_clear};
static usbd dev;
static usb_vendor vendor;
static uint8_t received[1024];
static uint32_t received_n;
static void on_rx(void* ctx, const uint8_t* data, uint16_t n) {
  (void)ctx;
  memcpy(received + received_n, data, n);
  received_n += n;
}

/* The host's side of one control transfer: SETUP, then it takes every IN packet (and sends the
 * status OUT) until the device goes quiet. Returns the bytes read, or -1 on a stall. */
static int control(uint8_t type, uint8_t request, uint16_t value, uint16_t index, uint16_t length) {
  const uint8_t setup[8] = {type, request, (uint8_t)value, (uint8_t)(value >> 8), (uint8_t)index, (uint8_t)(index >> 8), (uint8_t)length, (uint8_t)(length >> 8)};
  fake.ep0_in_n = 0;
  fake.ep0_packet_count = 0;
  fake.in_pending = 0;
  usbd_setup(&dev, setup);
  if (fake.stalled_ep0) return -1;
  for (int guard = 0; fake.in_pending && guard < 32; ++guard) {
    fake.in_pending = 0;
    usbd_in_done(&dev, 0x80);
  }
  if (dev.ep0_state == EP0_STATUS_OUT) usbd_out_data(&dev, 0x00, 0, 0);  // the host's status stage
  CHECK_EQ(dev.ep0_state, EP0_IDLE);
  return fake.ep0_in_n;
}

static void enumeration(void) {
  memset(&fake, 0, sizeof fake);
  usb_vendor_init(&vendor, on_rx, 0);
  usbd_init(&dev, &dcd, &vendor, 0x0E3A2385u);
  // Linux asks for 64 bytes of the device descriptor first, at address 0
  CHECK_EQ(control(0x80, 6, 0x0100, 0, 64), 18);
  CHECK_EQ(fake.ep0_packet_count, 1);  // 18 < 64: a short packet ends it, no ZLP
  CHECK_EQ(fake.ep0_in[0], 18);
  CHECK_EQ(fake.ep0_in[8] | (fake.ep0_in[9] << 8), SB_USB_VENDOR_ID);
  CHECK_EQ(fake.ep0_in[10] | (fake.ep0_in[11] << 8), SB_USB_PRODUCT_ID);
  CHECK_EQ(control(0x00, 5, 12, 0, 0), 0);
  CHECK_EQ(fake.address, 12);  // after the status stage
  CHECK_EQ(control(0x80, 6, 0x0200, 0, 9), 9);  // the configuration's header, then all of it
  const uint16_t total = (uint16_t)(fake.ep0_in[2] | (fake.ep0_in[3] << 8));
  CHECK_EQ(control(0x80, 6, 0x0200, 0, 255), total);
  CHECK_EQ(fake.ep0_in[9 + 5], 0xFF);  // a vendor-class interface
  CHECK_EQ(fake.ep0_in[18 + 2], SB_USB_EP_OUT);
  CHECK_EQ(fake.ep0_in[25 + 2], SB_USB_EP_IN);
  // strings: languages, the serial number is the box id
  CHECK_EQ(control(0x80, 6, 0x0300, 0, 255), 4);
  CHECK_EQ(control(0x80, 6, 0x0303, 0x0409, 255), 2 + 2 * 8);
  CHECK_EQ(fake.ep0_in[2], '0');
  CHECK_EQ(fake.ep0_in[4], 'E');
  CHECK_EQ(control(0x80, 6, 0x0309, 0x0409, 255), -1);  // no such string
  CHECK_EQ(control(0x80, 6, 0x0600, 0, 10), -1);        // device qualifier: full speed only
  CHECK(!usbd_configured(&dev));
  CHECK_EQ(control(0x00, 9, 1, 0, 0), 0);
  CHECK(usbd_configured(&dev));
  CHECK(fake.opened[0] && fake.opened[1]);
  CHECK_EQ(fake.armed_out1, 1);
  CHECK_EQ(control(0x80, 8, 0, 0, 1), 1);
  CHECK_EQ(fake.ep0_in[0], 1);
}

static void refusals_and_halts(void) {
  CHECK_EQ(control(0x40, 0x99, 0, 0, 0), -1);   // a vendor request: none
  CHECK_EQ(control(0x21, 0x22, 0, 0, 0), -1);   // a class request: none
  CHECK_EQ(control(0x00, 0x33, 0, 0, 0), -1);   // an unknown standard request
  CHECK_EQ(control(0x00, 9, 7, 0, 0), -1);      // no configuration 7
  CHECK_EQ(control(0x00, 9, 1, 0, 4), -1);      // a host-to-device request with data
  CHECK(usbd_configured(&dev));                 // a stall leaves the state as it was
  CHECK_EQ(control(0x02, 3, 0, SB_USB_EP_IN, 0), 0);  // SET_FEATURE ENDPOINT_HALT on bulk IN
  CHECK(fake.halted_in);
  CHECK_EQ(control(0x82, 0, 0, SB_USB_EP_IN, 2), 2);
  CHECK_EQ(fake.ep0_in[0], 1);
  CHECK_EQ(control(0x02, 1, 0, SB_USB_EP_IN, 0), 0);  // CLEAR_FEATURE
  CHECK(!fake.halted_in);
  CHECK_EQ(control(0x82, 0, 0, 0x85, 2), -1);   // no such endpoint
  CHECK(dev.stalls >= 8);
}

static void control_reads_end_where_the_host_expects(void) {
  // as long as asked: one packet, no zero-length packet after it; shorter than the descriptor:
  // cut to what was asked
  CHECK_EQ(control(0x80, 6, 0x0200, 0, 32), 32);
  CHECK_EQ(fake.ep0_packet_count, 1);
  CHECK_EQ(control(0x80, 6, 0x0200, 0, 20), 20);
  CHECK_EQ(fake.ep0_packet_count, 1);
  CHECK_EQ(control(0x80, 6, 0x0100, 0, 8), 8);  // an old host's first 8 bytes
  CHECK_EQ(fake.ep0_in[7], USB_EP0_SIZE);
}

/* The box writes `n` bytes; the host takes every IN packet until the endpoint goes quiet. */
static size_t send_to_host(const uint8_t* bytes, size_t n) {
  const size_t taken = usb_vendor_write(&vendor, bytes, n);
  usb_vendor_flush(&vendor);
  for (int guard = 0; fake.in_pending && guard < 16; ++guard) {
    fake.in_pending = 0;
    usbd_in_done(&dev, SB_USB_EP_IN);
  }
  return taken;
}

static void bulk_both_ways(void) {
  // OUT: packets reach the box's receiver and the endpoint is armed again
  const uint8_t a[64] = {1, 2, 3}, b[10] = {9, 9};
  received_n = 0;
  usbd_out_data(&dev, SB_USB_EP_OUT, a, 64);
  usbd_out_data(&dev, SB_USB_EP_OUT, b, 10);
  CHECK_EQ(received_n, 74);
  CHECK_EQ(received[64], 9);
  CHECK_EQ(fake.armed_out1, 3);
  // IN: 200 bytes go as 64 + 64 + 64 + 8; 128 bytes as 64 + 64 + a ZLP
  uint8_t frames[200];
  for (int i = 0; i < 200; ++i) frames[i] = (uint8_t)i;
  fake.bulk_in_n = fake.bulk_packets = fake.bulk_zlps = 0;
  CHECK_EQ(send_to_host(frames, 200), 200);
  CHECK_EQ(fake.bulk_in_n, 200);
  CHECK_EQ(fake.bulk_packets, 4);
  CHECK_EQ(fake.bulk_zlps, 0);
  CHECK(memcmp(fake.bulk_in, frames, 200) == 0);
  fake.bulk_in_n = fake.bulk_packets = 0;
  CHECK_EQ(send_to_host(frames, 128), 128);
  CHECK_EQ(fake.bulk_packets, 3);
  CHECK_EQ(fake.bulk_zlps, 1);
  // a full queue takes what fits; a bus reset closes the interface and drops nothing into it
  uint8_t big[USB_VENDOR_TX_BYTES + 100];
  memset(big, 0x5A, sizeof big);
  CHECK_EQ(usb_vendor_write(&vendor, big, sizeof big), USB_VENDOR_TX_BYTES);
  usbd_bus_reset(&dev);
  CHECK(!usbd_configured(&dev));
  CHECK_EQ(usb_vendor_write(&vendor, frames, 10), 0);
  CHECK(!fake.opened[0] && !fake.opened[1]);
}

void test_usb(void) {
  enumeration();
  refusals_and_halts();
  control_reads_end_where_the_host_expects();
  bulk_both_ways();
}
