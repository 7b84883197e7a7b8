/* The 64-bit clock across wraps of a 16-bit counter, the edge queue full, the LED code. */
#include <string.h>

#include "../core/sb_clock64.h"
#include "../core/sb_edge_queue.h"
#include "../core/sb_led_code.h"
#include "sb_test.h"

static void clock64(void) {
  sb_clock64 c;
  sb_clock64_init(&c, 16);
  // The counter is read at irregular times, always within one wrap (65536 ticks) of the last.
  uint64_t t = 0;
  uint32_t step = 1;
  int wrong = 0;
  for (int i = 0; i < 150000; ++i) {
    step = (step * 1103515245u + 12345u);
    const uint64_t dt = (step >> 8) % 65000u;
    const uint64_t captured = t + dt / 2;  // an edge between two readings
    t += dt;
    if (sb_clock64_now(&c, (uint32_t)(t & 0xFFFF)) != t) ++wrong;
    if (sb_clock64_before(&c, (uint32_t)(captured & 0xFFFF)) != captured) ++wrong;
  }
  CHECK_EQ(wrong, 0);
  CHECK(t > (1ull << 32));  // well past many wraps, and past 32 bits
  sb_clock64 c32;
  sb_clock64_init(&c32, 32);
  CHECK_EQ(sb_clock64_now(&c32, 0xFFFFFFF0u), 0xFFFFFFF0ull);
  CHECK_EQ(sb_clock64_now(&c32, 0x10u), 0x100000010ull);
  CHECK_EQ(sb_clock64_before(&c32, 0xFFFFFFFFu), 0xFFFFFFFFull);
}

static void queue(void) {
  static sb_edge_queue q;
  sb_edge_queue_init(&q);
  for (uint32_t i = 0; i < SB_EDGE_QUEUE_SIZE + 10; ++i) CHECK_EQ(sb_edge_queue_push(&q, 1, SB_EDGE_RISING, i), i);
  CHECK_EQ(q.dropped, 10);
  CHECK_EQ(sb_edge_queue_count(&q), SB_EDGE_QUEUE_SIZE);
  sb_edge out[SB_EDGE_QUEUE_SIZE];
  CHECK_EQ(sb_edge_queue_pop(&q, out, 5), 5);
  CHECK_EQ(out[4].counter, 4);
  CHECK_EQ(sb_edge_queue_push(&q, 1, SB_EDGE_RISING, 9999), SB_EDGE_QUEUE_SIZE + 10);  // the counter counted the drops
  CHECK_EQ(sb_edge_queue_push(&q, SB_OUTPUT_CHANNEL(0), SB_EDGE_RISING, 9999), 0);     // outputs count apart
  CHECK_EQ(sb_edge_queue_pop(&q, out, SB_EDGE_QUEUE_SIZE), SB_EDGE_QUEUE_SIZE - 3);
  CHECK_EQ(out[0].counter, 5);  // oldest first
  CHECK_EQ(out[SB_EDGE_QUEUE_SIZE - 5].counter, SB_EDGE_QUEUE_SIZE + 10);
  CHECK_EQ(out[SB_EDGE_QUEUE_SIZE - 4].channel, SB_OUTPUT_CHANNEL(0));
  CHECK_EQ(sb_edge_queue_count(&q), 0);
}

void test_clock_and_queue(void) {
  clock64();
  queue();
}

void test_led_code(void) {
  // A maximal-length sequence: the state comes back after 32767 steps and not before, so every
  // window of 15 bits is unique and names its pulse.
  static uint8_t seen[(1u << SB_LED_CODE_BITS) / 8];
  memset(seen, 0, sizeof seen);
  uint16_t s = sb_led_code_state(0);
  int repeats = 0;
  for (uint32_t i = 0; i < SB_LED_CODE_PERIOD; ++i) {
    if (seen[s >> 3] & (1u << (s & 7))) ++repeats;
    seen[s >> 3] |= (uint8_t)(1u << (s & 7));
    s = sb_led_code_step(s);
  }
  CHECK_EQ(repeats, 0);
  CHECK_EQ(s, sb_led_code_state(0));
  CHECK_EQ(sb_led_code_state(100), sb_led_code_state(100 + SB_LED_CODE_PERIOD));
  // the bits shown are the low bits of the states in order
  uint16_t t = sb_led_code_state(0);
  for (uint32_t i = 0; i < 50; ++i, t = sb_led_code_step(t)) CHECK_EQ(sb_led_code_bit(i), t & 1u);
}
