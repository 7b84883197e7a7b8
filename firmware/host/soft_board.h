/* A board for the firmware core made of this host: a 1 MHz box clock from CLOCK_MONOTONIC, a
 * generated mocap sync on input 0 (its rate and its error in ppm set), trigger pulses fired when
 * due, and the host bytes over a file descriptor (a socket). It is the fake that stands in for
 * the hardware in tests and demos (DESIGN.md section 8): the core, protocol and timing logic are
 * the firmware's own; only the pins are simulated. */
#ifndef SB_SOFT_BOARD_H
#define SB_SOFT_BOARD_H
#include <stdint.h>

#include "../core/sb_box.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  double sync_hz;       /* the generated mocap sync on input 0; 0: none */
  double sync_ppm;      /* its rate error against the box clock */
  uint32_t box_id;
  int64_t origin_ns;    /* CLOCK_MONOTONIC at box tick 0 */
} soft_board_options;

typedef struct {
  soft_board_options options;
  sb_hal hal;
  sb_box box;
  uint64_t due[SB_MAX_OUTPUTS];
  int set[SB_MAX_OUTPUTS];
  double next_sync_tick;
  uint32_t garbage_bursts; /* junk frames to put on the wire next (a fault drill) */
} soft_board;

int64_t soft_board_monotonic_ns(void);
void soft_board_init(soft_board* b, const soft_board_options* options);
uint64_t soft_board_now(const soft_board* b);
/* One turn of the board's main loop: bytes read from `fd`, edges and pulses up to now, bytes
 * out to `fd`. Returns -1 when the peer closed the link or it failed, else 0. */
int soft_board_step(soft_board* b, int fd);

#ifdef __cplusplus
}
#endif
#endif
