/* The sync box on an STM32F103 (a "blue pill": 8 MHz crystal, 64 KB flash, 20 KB RAM):
 *   PA0  TIM2_CH1  input capture: the mocap system's sync out (input 0)
 *   PA1  TIM2_CH2  input capture: a camera's strobe (input 1)
 *   PA2  TIM2_CH3  output compare: camera trigger (output 0)
 *   PA3  TIM2_CH4  output compare: camera trigger (output 1)
 *   PC13           the LED (active low): the frame code
 *   PA11/PA12      USB (the protocol on the vendor interface's bulk endpoints)
 * TIM2 counts at 1 MHz (72 MHz / 72) and is extended to 64 bits by its overflow interrupt; edges
 * are captured by the timer (their tick exact, whatever the interrupt's latency) and pulses set by
 * output compare (exact to the tick). A pulse due more than half a wrap ahead (32 ms) waits in
 * `due` until the counter comes within reach.
 *
 * Not yet run on a board: written to RM0008, built in CI and held to its flash and RAM budget. */
#include "../../core/sb_box.h"
#include "../../core/sb_clock64.h"
#include "../../usb/usb_device.h"
#include "../../usb/usb_vendor.h"
#include "dcd_stm32f1.h"
#include "stm32f103.h"

#define TIMER_HZ 1000000u
#define OUTPUTS 2

static sb_clock64 clock64;
static sb_box box;
static usbd usb;
static usb_vendor vendor;

/* per output: the pulse the core asked for, and where the compare channel is in it */
static struct {
  uint64_t due, fall;
  uint32_t pulse_ticks;
  enum { IDLE, PENDING, RISE_SET, FALL_SET } state;
} out[OUTPUTS];

static uint64_t now_from_irq(void) { return sb_clock64_now(&clock64, TIM2_CNT & 0xFFFFu); }
static uint64_t now_from_main(void) {
  irq_off();
  const uint64_t t = now_from_irq();
  irq_on();
  return t;
}

/* OCxM: 001 active on match, 010 inactive on match (TIM2_CCMR2 holds channels 3 and 4). */
static void set_compare(uint8_t k, uint64_t at, uint32_t mode) {
  const uint32_t shift = k == 0 ? 4u : 12u;
  TIM2_CCMR2 = (TIM2_CCMR2 & ~(7u << shift)) | (mode << shift);
  TIM2_CCR(3u + k) = (uint32_t)(at & 0xFFFFu);
  TIM2_DIER |= 1u << (3u + k);
}

/* Arms the compare for output k when its next edge is within half a wrap. */
static void arm(uint8_t k, uint64_t now) {
  if (out[k].state == PENDING && out[k].due - now < 0x8000u) {
    set_compare(k, out[k].due, 1u);
    out[k].state = RISE_SET;
  }
}

static void schedule(void* ctx, uint8_t k, uint64_t due, uint32_t pulse_ticks) {
  (void)ctx;
  if (k >= OUTPUTS) return;
  out[k].due = due;
  out[k].pulse_ticks = pulse_ticks;
  if (out[k].state != FALL_SET) out[k].state = PENDING;  /* a pulse in progress finishes first: armed after its fall */
  arm(k, now_from_irq());
}
static void cancel(void* ctx, uint8_t k) {
  (void)ctx;
  if (k < OUTPUTS && out[k].state != FALL_SET) {
    out[k].state = IDLE;
    TIM2_DIER &= ~(1u << (3u + k));
  }
}
static void led(void* ctx, int on) {
  (void)ctx;
  GPIOC_BSRR = on ? (1u << (13 + 16)) : (1u << 13);  /* active low */
}

void TIM2_IRQHandler(void) {
  const uint32_t sr = TIM2_SR;
  TIM2_SR = ~sr;  /* rc_w0: clear what was read */
  const uint64_t now = now_from_irq();
  if (sr & (1u << 1)) sb_box_on_input_edge(&box, 0, 1, sb_clock64_before(&clock64, TIM2_CCR(1)));
  if (sr & (1u << 2)) sb_box_on_input_edge(&box, 1, 1, sb_clock64_before(&clock64, TIM2_CCR(2)));
  for (uint8_t k = 0; k < OUTPUTS; ++k) {
    if (!(sr & (1u << (3u + k)))) continue;
    if (out[k].state == RISE_SET) {
      const uint64_t rose = out[k].due;
      out[k].fall = rose + out[k].pulse_ticks;
      set_compare(k, out[k].fall, 2u);
      out[k].state = FALL_SET;
      sb_box_on_fired(&box, k, rose);  /* may schedule the next pulse: it waits for the fall */
    } else if (out[k].state == FALL_SET) {
      out[k].state = out[k].due > out[k].fall ? PENDING : IDLE;
      if (out[k].state == IDLE) TIM2_DIER &= ~(1u << (3u + k));
    }
  }
  for (uint8_t k = 0; k < OUTPUTS; ++k) arm(k, now);
}

static void clocks(void) {
  RCC_CR |= 1u << 16;  /* HSE on */
  while (!(RCC_CR & (1u << 17))) {
  }
  FLASH_ACR = 0x12u;  /* prefetch, two wait states for 72 MHz */
  /* PLL = HSE x 9 = 72 MHz; AHB 72, APB1 36 (TIM2 at 72), APB2 72; USB 72 / 1.5 = 48 MHz */
  RCC_CFGR = (7u << 18) | (1u << 16) | (4u << 8);
  RCC_CR |= 1u << 24;
  while (!(RCC_CR & (1u << 25))) {
  }
  RCC_CFGR |= 2u;
  while (((RCC_CFGR >> 2) & 3u) != 2u) {
  }
}

static void pins_and_timer(void) {
  RCC_APB2ENR |= (1u << 0) | (1u << 2) | (1u << 4);  /* AFIO, GPIOA, GPIOC */
  RCC_APB1ENR |= 1u << 0;                             /* TIM2 */
  /* PA0, PA1 floating inputs (4); PA2, PA3 alternate push-pull 2 MHz (0xA) */
  GPIOA_CRL = (GPIOA_CRL & 0xFFFF0000u) | 0x0000AA44u;
  GPIOC_CRH = (GPIOC_CRH & ~(0xFu << 20)) | (0x2u << 20);  /* PC13 push-pull output */
  led(0, 0);
  TIM2_PSC = 72u - 1u;
  TIM2_ARR = 0xFFFFu;
  TIM2_CCMR1 = (1u << 0) | (1u << 8);               /* CH1, CH2: input capture on TI1, TI2 */
  TIM2_CCER = (1u << 0) | (1u << 4) | (1u << 8) | (1u << 12);  /* captures and compare outputs on, rising */
  TIM2_EGR = 1u;                                    /* load the prescaler */
  TIM2_SR = 0;
  TIM2_DIER = (1u << 0) | (1u << 1) | (1u << 2);    /* overflow, both captures */
  NVIC_ISER0 = 1u << IRQ_TIM2;
  TIM2_CR1 = 1u;
}

static void from_host(void* ctx, const uint8_t* data, uint16_t n) {
  (void)ctx;
  const uint64_t now = now_from_main();
  irq_off();  /* a request (START, CONFIGURE) changes what the timer interrupt uses */
  sb_box_rx(&box, data, n, now);
  irq_on();
}

int main(void) {
  clocks();
  sb_clock64_init(&clock64, 16);
  static const sb_hal hal = {0, schedule, cancel, led};
  const sb_hello_reply id = {0, 2, OUTPUTS, 0, TIMER_HZ, 0x000100, UID0 ^ UID1 ^ UID2};
  sb_box_init(&box, &hal, &id);
  usb_vendor_init(&vendor, from_host, 0);
  usbd_init(&usb, dcd_stm32f1(), &vendor, id.box_id);
  dcd_stm32f1_init(&usb);
  pins_and_timer();
  static uint8_t frames[512];
  for (;;) {
    dcd_stm32f1_poll();
    const size_t room = usb_vendor_room(&vendor);
    if (usbd_configured(&usb) && room >= SB_MAX_FRAME) {
      const size_t n = sb_box_poll(&box, now_from_main(), frames, room < sizeof frames ? room : sizeof frames);
      usb_vendor_write(&vendor, frames, n);
    }
    usb_vendor_flush(&vendor);
  }
}
