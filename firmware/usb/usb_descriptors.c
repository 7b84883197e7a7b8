/* The sync box's descriptors: one configuration, one vendor-class interface with a bulk OUT and
 * a bulk IN endpoint (the protocol's byte stream both ways), bus powered, 100 mA. */
#include "../protocol/syncbox_protocol.h"
#include "usb_device.h"

#define LO(x) (uint8_t)((x) & 0xFF)
#define HI(x) (uint8_t)(((x) >> 8) & 0xFF)

static const uint8_t device_descriptor[18] = {
    18, 1,                 /* bLength, DEVICE */
    0x00, 0x02,            /* USB 2.0 */
    0x00, 0x00, 0x00,      /* class per interface */
    USB_EP0_SIZE,
    LO(SB_USB_VENDOR_ID), HI(SB_USB_VENDOR_ID), LO(SB_USB_PRODUCT_ID), HI(SB_USB_PRODUCT_ID),
    0x00, 0x01,            /* bcdDevice 1.00 */
    1, 2, 3,               /* manufacturer, product, serial strings */
    1};                    /* one configuration */

static const uint8_t config_descriptor[32] = {
    9, 2, 32, 0,           /* CONFIGURATION, total length 32 */
    1, 1, 0,               /* one interface, value 1, no string */
    0x80, 50,              /* bus powered, 100 mA */
    9, 4, 0, 0, 2,         /* INTERFACE 0, alt 0, 2 endpoints */
    0xFF, 0x00, 0x00, 0,   /* vendor class */
    7, 5, SB_USB_EP_OUT, USB_EP_BULK, LO(USB_BULK_SIZE), HI(USB_BULK_SIZE), 0,
    7, 5, SB_USB_EP_IN, USB_EP_BULK, LO(USB_BULK_SIZE), HI(USB_BULK_SIZE), 0};

const uint8_t* usb_device_descriptor(uint16_t* n) {
  *n = sizeof device_descriptor;
  return device_descriptor;
}

const uint8_t* usb_config_descriptor(uint16_t* n) {
  *n = sizeof config_descriptor;
  return config_descriptor;
}

static uint16_t ascii_string(const char* s, uint8_t* buf) {
  uint16_t n = 2;
  for (; *s && n < 62; ++s) {
    buf[n++] = (uint8_t)*s;
    buf[n++] = 0;
  }
  buf[0] = (uint8_t)n;
  buf[1] = 3;
  return n;
}

uint16_t usb_string_descriptor(uint8_t index, uint32_t serial, uint8_t* buf) {
  switch (index) {
    case 0:  /* the languages: US English */
      buf[0] = 4, buf[1] = 3, buf[2] = 0x09, buf[3] = 0x04;
      return 4;
    case 1: return ascii_string("mvalign", buf);
    case 2: return ascii_string("mvalign sync box", buf);
    case 3: {
      char hex[9];
      for (int i = 0; i < 8; ++i) hex[i] = "0123456789ABCDEF"[(serial >> (28 - 4 * i)) & 0xF];
      hex[8] = 0;
      return ascii_string(hex, buf);
    }
    default: return 0;
  }
}
