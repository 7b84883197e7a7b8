#include "fake_hal.h"

#include <string.h>

#include "sb_test.h"

static void fake_schedule(void* ctx, uint8_t output, uint64_t due, uint32_t pulse_ticks) {
  fake_board* b = ctx;
  (void)pulse_ticks;
  b->set[output] = 1;
  b->due[output] = due;
  ++b->schedules;
}

static void fake_cancel(void* ctx, uint8_t output) {
  fake_board* b = ctx;
  b->set[output] = 0;
  ++b->cancels;
}

static void fake_led(void* ctx, int on) {
  fake_board* b = ctx;
  if (b->led_writes < sizeof b->led_history) b->led_history[b->led_writes] = (uint8_t)on;
  ++b->led_writes;
  b->led_on = on;
}

sb_hal fake_hal(fake_board* board) {
  memset(board, 0, sizeof *board);
  const sb_hal hal = {board, fake_schedule, fake_cancel, fake_led};
  return hal;
}

int fake_fire_due(fake_board* board, sb_box* box, uint64_t until, void (*on_fire)(void* ctx, uint8_t output, uint64_t t), void* ctx) {
  int fired = 0;
  for (;;) {
    int next = -1;
    for (int k = 0; k < SB_MAX_OUTPUTS; ++k)
      if (board->set[k] && board->due[k] <= until && (next < 0 || board->due[k] < board->due[next])) next = k;
    if (next < 0) return fired;
    const uint64_t t = board->due[next];
    board->set[next] = 0;
    if (on_fire) on_fire(ctx, (uint8_t)next, t);
    sb_box_on_fired(box, (uint8_t)next, t);
    ++fired;
  }
}

void fake_host_init(fake_host* h) {
  h->seq = 0;
  sb_reader_init(&h->reader);
}

void fake_host_send(fake_host* h, sb_box* box, uint8_t type, const uint8_t* payload, uint8_t n, uint64_t now) {
  uint8_t frame[SB_MAX_FRAME];
  const size_t size = sb_frame_write(type, h->seq++, payload, n, frame);
  sb_box_rx(box, frame, size, now);
}

int fake_host_read(fake_host* h, sb_box* box, uint64_t now, size_t cap, void (*on_packet)(void* ctx, const sb_packet* p), void* ctx) {
  static uint8_t bytes[4096];
  if (cap > sizeof bytes) cap = sizeof bytes;
  const size_t n = sb_box_poll(box, now, bytes, cap);
  const uint8_t* at = bytes;
  sb_packet p;
  int packets = 0;
  for (;;) {
    const int r = sb_reader_feed(&h->reader, &at, bytes + n, &p);
    if (r < 0) break;
    CHECK_EQ(r, SB_OK);
    if (r != SB_OK) continue;
    ++packets;
    if (on_packet) on_packet(ctx, &p);
  }
  return packets;
}
