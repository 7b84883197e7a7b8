/* The USB device controller driver interface (as TinyUSB's dcd): what the device core asks of
 * one MCU's USB peripheral. Each board provides one (boards/<mcu>/dcd_*.c); the tests a fake.
 * Endpoint addresses carry the direction in bit 7 (0x81: IN 1). Packets, not transfers: the core
 * splits and joins. */
#ifndef SB_USB_DCD_H
#define SB_USB_DCD_H
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { USB_EP_CONTROL = 0, USB_EP_BULK = 2 };

typedef struct {
  void* ctx;
  void (*set_address)(void* ctx, uint8_t address);  /* after the SET_ADDRESS status stage */
  void (*ep_open)(void* ctx, uint8_t ep, uint8_t type, uint16_t max_packet);
  void (*ep_close_all)(void* ctx);                  /* every endpoint but 0 (deconfigured, reset) */
  void (*transmit)(void* ctx, uint8_t ep, const uint8_t* data, uint16_t n); /* one IN packet, n <= max packet (0: a ZLP) */
  void (*receive)(void* ctx, uint8_t ep);           /* arm an OUT endpoint for one packet */
  void (*stall)(void* ctx, uint8_t ep);             /* 0x00 / 0x80 stall the control pipe until the next SETUP */
  void (*clear_stall)(void* ctx, uint8_t ep);
} usb_dcd;

#ifdef __cplusplus
}
#endif
#endif
