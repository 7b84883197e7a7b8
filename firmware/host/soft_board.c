#define _POSIX_C_SOURCE 200809L
#include "soft_board.h"

#include <errno.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

int64_t soft_board_monotonic_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void soft_schedule(void* ctx, uint8_t output, uint64_t due, uint32_t pulse_ticks) {
  soft_board* b = ctx;
  (void)pulse_ticks;
  b->due[output] = due;
  b->set[output] = 1;
}
static void soft_cancel(void* ctx, uint8_t output) { ((soft_board*)ctx)->set[output] = 0; }
static void soft_led(void* ctx, int on) { (void)ctx, (void)on; }

void soft_board_init(soft_board* b, const soft_board_options* options) {
  memset(b, 0, sizeof *b);
  b->options = *options;
  b->hal.ctx = b;
  b->hal.schedule = soft_schedule;
  b->hal.cancel = soft_cancel;
  b->hal.led = soft_led;
  const sb_hello_reply id = {0, 2, 2, 0, 1000000, 0x000100, options->box_id};
  sb_box_init(&b->box, &b->hal, &id);
  b->next_sync_tick = (double)soft_board_now(b) + 1000.0;
}

uint64_t soft_board_now(const soft_board* b) { return (uint64_t)((soft_board_monotonic_ns() - b->options.origin_ns) / 1000); }

static void fire_due(soft_board* b, uint64_t until) {
  for (int k = 0; k < SB_MAX_OUTPUTS; ++k)
    if (b->set[k] && b->due[k] <= until) {
      b->set[k] = 0;
      sb_box_on_fired(&b->box, (uint8_t)k, b->due[k]);
    }
}

int soft_board_step(soft_board* b, int fd) {
  uint8_t in[512], out[4096];
  const uint64_t now = soft_board_now(b);
  const ssize_t n = recv(fd, in, sizeof in, MSG_DONTWAIT);
  if (n == 0) return -1;
  if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return -1;
  if (n > 0) sb_box_rx(&b->box, in, (size_t)n, now);
  if (b->options.sync_hz > 0) {
    const double period = 1e6 / b->options.sync_hz * (1 - b->options.sync_ppm * 1e-6);
    while (b->next_sync_tick <= (double)now) {
      fire_due(b, (uint64_t)b->next_sync_tick);  // pulses due before this edge fire first
      sb_box_on_input_edge(&b->box, 0, 1, (uint64_t)b->next_sync_tick);
      b->next_sync_tick += period;
    }
  }
  fire_due(b, now);
  size_t m = 0;
  static const uint8_t junk[] = {0x42, 0x13, 0x37, 0x00}; /* a "frame" whose checksum cannot hold */
  for (; b->garbage_bursts > 0 && m + sizeof junk <= 64; --b->garbage_bursts, m += sizeof junk) memcpy(out + m, junk, sizeof junk);
  m += sb_box_poll(&b->box, now, out + m, sizeof out - m);
  for (size_t sent = 0; sent < m;) {
    const ssize_t w = send(fd, out + sent, m - sent, MSG_NOSIGNAL);
    if (w < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (w < 0) return -1;
    sent += (size_t)w;
  }
  return 0;
}
