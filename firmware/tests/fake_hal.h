/* A fake board for the core's tests: it records what the core asks of the hardware (pulses set,
 * the LED), and a host end that frames requests and reads the box's replies. */
#ifndef SB_FAKE_HAL_H
#define SB_FAKE_HAL_H
#include <stdint.h>

#include "../core/sb_box.h"

typedef struct {
  int set[SB_MAX_OUTPUTS];
  uint64_t due[SB_MAX_OUTPUTS];
  uint32_t schedules, cancels;
  int led_on;
  uint32_t led_writes;
  uint8_t led_history[256]; /* the first 256 LED writes */
} fake_board;

sb_hal fake_hal(fake_board* board);
/* Fires every pulse due by `until` in time order (sb_box_on_fired at its due time); returns how many. */
int fake_fire_due(fake_board* board, sb_box* box, uint64_t until, void (*on_fire)(void* ctx, uint8_t output, uint64_t t), void* ctx);

/* The host's end of the byte stream. */
typedef struct {
  uint16_t seq;
  sb_reader reader;
} fake_host;
void fake_host_init(fake_host* h);
void fake_host_send(fake_host* h, sb_box* box, uint8_t type, const uint8_t* payload, uint8_t n, uint64_t now);
/* Drains the box (at most `cap` bytes a poll) and passes each packet read to `on_packet`;
 * returns the number of packets. Bad frames fail the test. */
int fake_host_read(fake_host* h, sb_box* box, uint64_t now, size_t cap, void (*on_packet)(void* ctx, const sb_packet* p), void* ctx);
#endif
