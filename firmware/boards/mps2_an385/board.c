/* The sync box on QEMU's mps2-an385 (a Cortex-M3 board QEMU emulates): the firmware core with
 * its protocol on UART0 (QEMU's -serial), the box clock from the 32-bit APB timer 0 at the
 * 25 MHz peripheral clock, and, because an emulated board has no input pins, the mocap sync
 * generated on input 0 from that clock (100 Hz). Trigger outputs "fire" when the clock reaches
 * their due time (an output compare's job on real hardware). Polled, no interrupts: the
 * main loop takes a few microseconds a turn, far inside the 100 us the core asks as lead.
 *
 * This is the test board for the QEMU end-to-end (the host's real link code talking to the real
 * core over an emulated UART); boards/<mcu>/ for real hardware use the same core. */
#include <stdint.h>

#include "../../core/sb_box.h"
#include "../../core/sb_clock64.h"

#define REG(addr) (*(volatile uint32_t*)(addr))
/* CMSDK APB UART0 */
#define UART0_DATA REG(0x40004000u)
#define UART0_STATE REG(0x40004004u) /* bit 0: TX full, bit 1: RX full */
#define UART0_CTRL REG(0x40004008u)  /* bit 0: TX enable, bit 1: RX enable */
#define UART0_BAUDDIV REG(0x40004010u)
/* CMSDK APB timer 0: a 32-bit down-counter */
#define TIMER0_CTRL REG(0x40000000u) /* bit 0: enable */
#define TIMER0_VALUE REG(0x40000004u)
#define TIMER0_RELOAD REG(0x40000008u)

#define PCLK_HZ 25000000u
#define SYNC_HZ 100u

static sb_clock64 clock64;
static sb_box box;
static uint64_t due[SB_MAX_OUTPUTS];
static int set[SB_MAX_OUTPUTS];

static uint64_t now_ticks(void) { return sb_clock64_now(&clock64, 0xFFFFFFFFu - TIMER0_VALUE); }

static void schedule(void* ctx, uint8_t output, uint64_t at, uint32_t pulse_ticks) {
  (void)ctx, (void)pulse_ticks;
  due[output] = at;
  set[output] = 1;
}
static void cancel(void* ctx, uint8_t output) { (void)ctx, set[output] = 0; }
static void led(void* ctx, int on) { (void)ctx, (void)on; } /* no LED on the emulated board */

static void uart_write(const uint8_t* bytes, uint32_t n) {
  for (uint32_t i = 0; i < n; ++i) {
    while (UART0_STATE & 1u) {
    }
    UART0_DATA = bytes[i];
  }
}

static void fire_due(uint64_t until) {
  for (uint8_t k = 0; k < SB_MAX_OUTPUTS; ++k)
    if (set[k] && due[k] <= until) {
      set[k] = 0;
      sb_box_on_fired(&box, k, due[k]);
    }
}

int main(void) {
  UART0_BAUDDIV = 16;  /* the smallest divisor the UART takes; QEMU does not pace the bytes */
  UART0_CTRL = 3u;
  TIMER0_RELOAD = 0xFFFFFFFFu;
  TIMER0_VALUE = 0xFFFFFFFFu;
  TIMER0_CTRL = 1u;
  sb_clock64_init(&clock64, 32);
  static const sb_hal hal = {0, schedule, cancel, led};
  const sb_hello_reply id = {0, 2, 2, 0, PCLK_HZ, 0x000100, 0x0E3A2385u};
  sb_box_init(&box, &hal, &id);
  uint64_t next_sync = now_ticks() + PCLK_HZ / SYNC_HZ;
  uint8_t in[64], out[1024];
  for (;;) {
    uint32_t n = 0;
    while ((UART0_STATE & 2u) && n < sizeof in) in[n++] = (uint8_t)UART0_DATA;
    const uint64_t now = now_ticks();
    if (n) sb_box_rx(&box, in, n, now);
    while (next_sync <= now) {
      fire_due(next_sync);  /* pulses due before this edge fire first */
      sb_box_on_input_edge(&box, 0, 1, next_sync);
      next_sync += PCLK_HZ / SYNC_HZ;
    }
    fire_due(now);
    const size_t m = sb_box_poll(&box, now, out, sizeof out);
    if (m) uart_write(out, (uint32_t)m);
  }
}
