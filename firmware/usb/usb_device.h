/* The USB device core: enumeration (the standard requests of chapter 9), the control pipe's
 * transfers (data split into packets, a zero-length packet where the host needs one, the status
 * stage), the configuration state; the sync box's one vendor interface is opened on
 * SET_CONFIGURATION (usb_vendor.h). Driven by the board's driver from its interrupt:
 * usbd_bus_reset, usbd_setup, usbd_in_done, usbd_out_data. Full speed, EP0 of 64 bytes. */
#ifndef SB_USB_DEVICE_H
#define SB_USB_DEVICE_H
#include <stddef.h>
#include <stdint.h>

#include "usb_dcd.h"

#ifdef __cplusplus
extern "C" {
#endif

#define USB_EP0_SIZE 64
#define USB_BULK_SIZE 64

struct usb_vendor;

typedef struct {
  const usb_dcd* dcd;
  struct usb_vendor* vendor;
  uint32_t serial;              /* shown as the serial number string (the box id, hex) */
  uint8_t address, configuration;
  /* the control transfer in progress */
  enum { EP0_IDLE, EP0_DATA_IN, EP0_STATUS_OUT, EP0_STATUS_IN } ep0_state;
  const uint8_t* in_data;
  uint16_t in_left, in_asked;
  int in_needs_zlp;
  uint8_t pending_address;       /* applied after the status stage */
  int address_pending;
  uint8_t halted;                 /* bit 0: bulk OUT, bit 1: bulk IN (SET_FEATURE ENDPOINT_HALT) */
  uint8_t scratch[64];           /* built replies (strings, status) */
  uint32_t setups, stalls;
} usbd;

void usbd_init(usbd* d, const usb_dcd* dcd, struct usb_vendor* vendor, uint32_t serial);
void usbd_bus_reset(usbd* d);
void usbd_setup(usbd* d, const uint8_t setup[8]);
void usbd_in_done(usbd* d, uint8_t ep);                               /* an IN packet went */
void usbd_out_data(usbd* d, uint8_t ep, const uint8_t* data, uint16_t n);  /* an OUT packet came */
int usbd_configured(const usbd* d);

/* The descriptors (usb_descriptors.c). */
const uint8_t* usb_device_descriptor(uint16_t* n);
const uint8_t* usb_config_descriptor(uint16_t* n);
/* String `index` as a descriptor in `buf` (64 bytes); 0 if there is none. */
uint16_t usb_string_descriptor(uint8_t index, uint32_t serial, uint8_t* buf);

#ifdef __cplusplus
}
#endif
#endif
