/* One camera trigger output, phase-locked to an input (the mocap system's sync out) or free
 * running on the box's clock.
 *
 * The input's edges are followed by a second-order loop (an alpha-beta filter on the edge
 * times: phase and period), so that measurement jitter is averaged and a drifting input rate is
 * tracked. Pulse j of a FOLLOW output is due at input position n0 + j x div / mul (n0: the input
 * edge at which the output started), `phase_ticks` after it; the board sets an output compare
 * for it. Times are box ticks; the loop keeps them in fixed point (time Q8, period Q16). */
#ifndef SB_TRIGGER_H
#define SB_TRIGGER_H
#include <stdint.h>

#include "../protocol/syncbox_protocol.h"

#define SB_LOCK_EDGES 8 /* edges accepted in a row before the output is locked */

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  sb_output_config config;
  /* the input's line: t(n) = anchor + (n - anchor_n) x period */
  int edges_seen;       /* since the loop (re)started */
  int outliers_in_row;
  uint32_t anchor_n;
  int64_t anchor_q8;    /* [ticks x 2^8] */
  int64_t period_q16;   /* [ticks x 2^16] */
  int32_t last_error_ticks; /* last input edge against the loop's prediction */
  /* the pulses */
  int started;          /* pulses have an origin (n0, or the start time of a FREE output) */
  uint32_t n0;
  uint64_t free_start;
  uint32_t next_pulse;  /* j of the next pulse to fire */
} sb_trigger;

void sb_trigger_init(sb_trigger* t, const sb_output_config* config);
/* An input edge (its channel counter and time). Returns 1 if the loop accepted it. */
int sb_trigger_on_input(sb_trigger* t, uint32_t counter, uint64_t t_ticks);
int sb_trigger_locked(const sb_trigger* t);
/* FREE outputs start at `now`; FOLLOW outputs start at their first input edge after lock. */
void sb_trigger_start(sb_trigger* t, uint64_t now);
/* The due time of the next pulse, skipping (and counting in *missed) those due before
 * `earliest`. Returns 0 when there is nothing to schedule (off, or not locked yet). */
int sb_trigger_next(sb_trigger* t, uint64_t earliest, uint64_t* due, uint32_t* missed);
/* The due time of the next pulse as the loop now predicts it, skipping nothing. */
int sb_trigger_due(const sb_trigger* t, uint64_t* due);
/* The pulse sb_trigger_next gave has fired. */
void sb_trigger_fired(sb_trigger* t);
#ifdef __cplusplus
}
#endif
#endif
