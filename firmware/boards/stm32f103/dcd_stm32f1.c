/* The USB device controller driver for the STM32F1's full-speed USB peripheral (RM0008 ch. 23),
 * behind usb_dcd. Polled from the main loop (dcd_stm32f1_poll), so the device core and the
 * vendor class run in one context. Packet memory: the buffer table at 0, EP0 at 64/128, EP1 at
 * 192 (IN) and 256 (OUT), 64 bytes each.
 *
 * Not yet run on a board: written to the reference manual, built in CI. */
#include "dcd_stm32f1.h"

#include "stm32f103.h"

/* EPnR bits */
#define EP_CTR_RX 0x8000u
#define EP_DTOG_RX 0x4000u
#define EP_STAT_RX 0x3000u
#define EP_SETUP 0x0800u
#define EP_TYPE 0x0600u
#define EP_KIND 0x0100u
#define EP_CTR_TX 0x0080u
#define EP_DTOG_TX 0x0040u
#define EP_STAT_TX 0x0030u
#define EP_EA 0x000Fu
#define EP_TYPE_BULK 0x0000u
#define EP_TYPE_CONTROL 0x0200u
#define STAT_STALL 1u
#define STAT_NAK 2u
#define STAT_VALID 3u
/* ISTR / CNTR */
#define USB_CTR 0x8000u
#define USB_RESET 0x0400u
#define USB_FRES 0x0001u
#define USB_PDWN 0x0002u

#define BUF_EP0_TX 64u
#define BUF_EP0_RX 128u
#define BUF_EP1_TX 192u
#define BUF_EP1_RX 256u
#define COUNT_RX_64 0x8400u /* BL_SIZE 1 (32-byte blocks), NUM_BLOCK 1: 64 bytes */

static usbd* device;

/* The buffer table: per endpoint ADDR_TX, COUNT_TX, ADDR_RX, COUNT_RX (half-words). */
static void btable(uint8_t n, uint16_t tx, uint16_t rx) {
  USB_PMA(8u * n + 0u) = tx;
  USB_PMA(8u * n + 2u) = 0;
  USB_PMA(8u * n + 4u) = rx;
  USB_PMA(8u * n + 6u) = COUNT_RX_64;
}

/* The toggle bits are written as what to flip: the wanted status XOR the current one. */
static void set_stat_tx(uint8_t n, uint32_t stat) {
  const uint32_t r = USB_EPR(n);
  USB_EPR(n) = ((r & (EP_TYPE | EP_KIND | EP_EA | EP_STAT_TX)) ^ (stat << 4)) | EP_CTR_RX | EP_CTR_TX;
}
static void set_stat_rx(uint8_t n, uint32_t stat) {
  const uint32_t r = USB_EPR(n);
  USB_EPR(n) = ((r & (EP_TYPE | EP_KIND | EP_EA | EP_STAT_RX)) ^ (stat << 12)) | EP_CTR_RX | EP_CTR_TX;
}
static void clear_ctr_rx(uint8_t n) { USB_EPR(n) = (USB_EPR(n) & (EP_TYPE | EP_KIND | EP_EA)) | EP_CTR_TX; }
static void clear_ctr_tx(uint8_t n) { USB_EPR(n) = (USB_EPR(n) & (EP_TYPE | EP_KIND | EP_EA)) | EP_CTR_RX; }

static void d_set_address(void* ctx, uint8_t address) {
  (void)ctx;
  USB_DADDR = 0x80u | address;
}
static void d_ep_open(void* ctx, uint8_t ep, uint8_t type, uint16_t max_packet) {
  (void)ctx, (void)type, (void)max_packet;  /* one bulk endpoint pair, number 1, 64 bytes */
  const uint8_t n = ep & 0x7Fu;
  btable(n, BUF_EP1_TX, BUF_EP1_RX);
  const uint32_t r = USB_EPR(n);
  /* bulk, address n; the data toggles flipped back to DATA0 where set; both directions NAK until armed */
  USB_EPR(n) = EP_TYPE_BULK | n | EP_CTR_RX | EP_CTR_TX | (r & (EP_DTOG_RX | EP_DTOG_TX)) |
               ((r & (EP_STAT_RX | EP_STAT_TX)) ^ ((STAT_NAK << 12) | (STAT_NAK << 4)));
}
static void d_ep_close_all(void* ctx) {
  (void)ctx;
  for (uint8_t n = 1; n < 8; ++n) {
    const uint32_t r = USB_EPR(n);
    USB_EPR(n) = r & (EP_STAT_RX | EP_STAT_TX | EP_DTOG_RX | EP_DTOG_TX);  /* flip the set ones to 0: disabled */
  }
}
static void d_transmit(void* ctx, uint8_t ep, const uint8_t* data, uint16_t n) {
  (void)ctx;
  const uint8_t num = ep & 0x7Fu;
  const uint16_t buf = num == 0 ? BUF_EP0_TX : BUF_EP1_TX;
  for (uint16_t i = 0; i < n; i += 2) USB_PMA(buf + i) = (uint16_t)(data[i] | (i + 1 < n ? data[i + 1] << 8 : 0));
  USB_PMA(8u * num + 2u) = n;
  set_stat_tx(num, STAT_VALID);
}
static void d_receive(void* ctx, uint8_t ep) {
  (void)ctx;
  set_stat_rx(ep & 0x7Fu, STAT_VALID);
}
static void d_stall(void* ctx, uint8_t ep) {
  (void)ctx;
  if (ep & 0x80u) set_stat_tx(ep & 0x7Fu, STAT_STALL);
  else set_stat_rx(ep, STAT_STALL);
}
static void d_clear_stall(void* ctx, uint8_t ep) {
  (void)ctx;
  const uint8_t n = ep & 0x7Fu;
  if (n == 0) return;  /* EP0's stall ends with the next SETUP by itself */
  if (ep & 0x80u) set_stat_tx(n, STAT_NAK);
  else set_stat_rx(n, STAT_VALID);
}

static const usb_dcd dcd = {0, d_set_address, d_ep_open, d_ep_close_all, d_transmit, d_receive, d_stall, d_clear_stall};

const usb_dcd* dcd_stm32f1(void) { return &dcd; }

void dcd_stm32f1_init(usbd* d) {
  device = d;
  RCC_APB1ENR |= 1u << 23;  /* USB clock (48 MHz from the PLL, set up by the board) */
  USB_CNTR = USB_FRES;      /* powered, held in reset */
  for (volatile int i = 0; i < 1000; ++i) {
  }
  USB_CNTR = 0;
  USB_ISTR = 0;
  USB_BTABLE = 0;
}

static void bus_reset(void) {
  btable(0, BUF_EP0_TX, BUF_EP0_RX);
  USB_EPR(0) = EP_TYPE_CONTROL;  /* then status: RX valid, TX NAK */
  set_stat_rx(0, STAT_VALID);
  set_stat_tx(0, STAT_NAK);
  USB_DADDR = 0x80u;  /* enabled, address 0 */
  usbd_bus_reset(device);
}

void dcd_stm32f1_poll(void) {
  uint32_t istr = USB_ISTR;
  if (istr & USB_RESET) {
    USB_ISTR = ~USB_RESET;
    bus_reset();
  }
  uint8_t packet[64];
  while ((istr = USB_ISTR) & USB_CTR) {
    const uint8_t n = (uint8_t)(istr & 0x0Fu);
    const uint32_t r = USB_EPR(n);
    if (r & EP_CTR_RX) {
      uint16_t count = (uint16_t)(USB_PMA(8u * n + 6u) & 0x3FFu);
      if (count > sizeof packet) count = sizeof packet;
      const uint16_t buf = n == 0 ? BUF_EP0_RX : BUF_EP1_RX;
      for (uint16_t i = 0; i < count; i += 2) {
        const uint16_t w = (uint16_t)USB_PMA(buf + i);
        packet[i] = (uint8_t)w;
        if (i + 1 < count) packet[i + 1] = (uint8_t)(w >> 8);
      }
      clear_ctr_rx(n);
      if (n == 0 && (r & EP_SETUP) && count == 8) {
        usbd_setup(device, packet);
      } else {
        usbd_out_data(device, n, packet, count);
        if (n == 0) set_stat_rx(0, STAT_VALID);
      }
    }
    if (r & EP_CTR_TX) {
      clear_ctr_tx(n);
      usbd_in_done(device, (uint8_t)(0x80u | n));
    }
  }
}
