/* The sync box's logic, with no hardware calls inside: the board feeds it edges, timer
 * readings and host bytes, and drains the bytes it has for the host; it tells the board through
 * an sb_hal when to fire a trigger and what the LED shows.
 *
 * Concurrency: sb_box_on_input_edge and sb_box_on_fired run in interrupts; sb_box_rx and
 * sb_box_poll in the main loop. The only state they share is the edge queue (lock-free, single
 * producer per side) and the trigger loops, which the board must keep in one interrupt
 * priority (the capture and compare interrupts of one timer are). */
#ifndef SB_BOX_H
#define SB_BOX_H
#include <stddef.h>
#include <stdint.h>

#include "../protocol/syncbox_protocol.h"
#include "sb_edge_queue.h"
#include "sb_trigger.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SB_MAX_OUTPUTS 4
#define SB_REPLY_BYTES 512 /* replies (acks, pongs, status) waiting for the host */

typedef struct {
  void* ctx;
  /* Fire output `output` at box time `due` [ticks], high for `pulse_ticks`; replaces a pulse
   * already set on that output and not yet fired. */
  void (*schedule)(void* ctx, uint8_t output, uint64_t due, uint32_t pulse_ticks);
  void (*cancel)(void* ctx, uint8_t output);
  void (*led)(void* ctx, int on);
} sb_hal;

typedef struct {
  sb_hello_reply identity;
  const sb_hal* hal;
  uint32_t min_lead_ticks;    /* a pulse due sooner than this cannot be set in time */
  uint32_t flush_ticks;       /* edges wait at most this long for a fuller EDGES frame */

  sb_edge_queue edges;
  sb_trigger outputs[SB_MAX_OUTPUTS];
  int scheduled[SB_MAX_OUTPUTS];   /* a pulse is set on the output */
  uint64_t scheduled_due[SB_MAX_OUTPUTS];
  sb_led_config led;
  uint16_t led_state;
  int running;

  sb_reader reader;
  uint16_t tx_seq, rx_seq_next;
  int rx_seq_known;
  uint8_t replies[SB_REPLY_BYTES];
  size_t replies_used;
  int pong_pending;
  sb_pong pong;
  sb_status status;
} sb_box;

void sb_box_init(sb_box* box, const sb_hal* hal, const sb_hello_reply* identity);
/* Interrupts: an input edge at box time `t` [ticks]; a trigger pulse that fired at `t`. */
void sb_box_on_input_edge(sb_box* box, uint8_t input, int rising, uint64_t t);
void sb_box_on_fired(sb_box* box, uint8_t output, uint64_t t);
/* Main loop: bytes from the host that arrived by `now`. */
void sb_box_rx(sb_box* box, const uint8_t* bytes, size_t n, uint64_t now);
/* Main loop: whole frames for the host into `out` (at most `cap` bytes); returns the size.
 * Replies first, then edges (a full frame, or any once the oldest has waited flush_ticks). */
size_t sb_box_poll(sb_box* box, uint64_t now, uint8_t* out, size_t cap);
#ifdef __cplusplus
}
#endif
#endif
