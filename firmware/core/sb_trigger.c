#include "sb_trigger.h"

#include <string.h>

/* Loop gains: alpha 1/4 on the phase, beta 1/32 on the period (about critically damped). */
#define SB_ALPHA_SHIFT 2
#define SB_BETA_SHIFT 5
#define SB_MAX_GAP_EDGES 64 /* more missing input edges than this: the loop starts again */

void sb_trigger_init(sb_trigger* t, const sb_output_config* config) {
  memset(t, 0, sizeof *t);
  t->config = *config;
}

int sb_trigger_locked(const sb_trigger* t) { return t->edges_seen >= SB_LOCK_EDGES; }

static int64_t predict_q8(const sb_trigger* t, int64_t dn_times_mul, int64_t mul) {
  // anchor + dn x period, with dn = dn_times_mul / mul (a fractional input position)
  return t->anchor_q8 + (dn_times_mul * t->period_q16) / (mul * 256);
}

static void restart_loop(sb_trigger* t, uint32_t counter, uint64_t t_ticks) {
  t->edges_seen = 1;
  t->outliers_in_row = 0;
  t->anchor_n = counter;
  t->anchor_q8 = (int64_t)t_ticks * 256 + 128;
  t->period_q16 = 0;
  if (t->config.mode == SB_OUTPUT_FOLLOW) t->started = 0;  // pulses start again once locked
}

int sb_trigger_on_input(sb_trigger* t, uint32_t counter, uint64_t t_ticks) {
  if (t->config.mode != SB_OUTPUT_FOLLOW) return 0;
  const int32_t dn = (int32_t)(counter - t->anchor_n);
  // An input capture holds the tick the edge fell in: the edge was half a tick later on average.
  const int64_t measured_q8 = (int64_t)t_ticks * 256 + 128;
  if (t->edges_seen == 0 || dn <= 0 || dn > SB_MAX_GAP_EDGES) {
    restart_loop(t, counter, t_ticks);
    return 1;
  }
  if (t->edges_seen == 1) {  // the first period: measured outright
    t->period_q16 = (measured_q8 - t->anchor_q8) * 256 / dn;
    t->anchor_n = counter;
    t->anchor_q8 = measured_q8;
    t->edges_seen = 2;
    return 1;
  }
  const int64_t predicted = predict_q8(t, dn, 1);
  const int64_t error = measured_q8 - predicted;
  t->last_error_ticks = (int32_t)(error >> 8);
  // An edge a quarter period off its prediction is a glitch; three in a row, a new input.
  if ((error < 0 ? -error : error) > (t->period_q16 >> 10)) {
    if (++t->outliers_in_row >= 3) restart_loop(t, counter, t_ticks);
    return 0;
  }
  t->outliers_in_row = 0;
  t->anchor_n = counter;
  t->anchor_q8 = predicted + (error >> SB_ALPHA_SHIFT);
  t->period_q16 += ((error * 256) >> SB_BETA_SHIFT) / dn;
  if (t->edges_seen < SB_LOCK_EDGES) ++t->edges_seen;
  if (!t->started && sb_trigger_locked(t)) {
    t->started = 1;
    t->n0 = counter + 1;  // the first pulse locks to the next input edge, not to one already past
    t->next_pulse = 0;
  }
  return 1;
}

void sb_trigger_start(sb_trigger* t, uint64_t now) {
  t->next_pulse = 0;
  if (t->config.mode == SB_OUTPUT_FREE) {
    t->started = 1;
    t->free_start = now;
  }
}

static int64_t due_q8(const sb_trigger* t, uint32_t pulse) {
  if (t->config.mode == SB_OUTPUT_FREE) return (int64_t)((t->free_start + (uint64_t)pulse * t->config.period_ticks) << 8);
  const int64_t mul = t->config.mul, div = t->config.div;
  const int64_t from_anchor = (int64_t)pulse * div - (int64_t)(int32_t)(t->anchor_n - t->n0) * mul;
  return predict_q8(t, from_anchor, mul) + (int64_t)t->config.phase_ticks * 256;
}

static int has_pulses(const sb_trigger* t) {
  return t->config.mode != SB_OUTPUT_OFF && t->started && !(t->config.mode == SB_OUTPUT_FREE && t->config.period_ticks == 0);
}

int sb_trigger_due(const sb_trigger* t, uint64_t* due) {
  if (!has_pulses(t)) return 0;
  *due = (uint64_t)((due_q8(t, t->next_pulse) + 128) >> 8);
  return 1;
}

int sb_trigger_next(sb_trigger* t, uint64_t earliest, uint64_t* due, uint32_t* missed) {
  if (!has_pulses(t)) return 0;
  const int64_t earliest_q8 = (int64_t)earliest * 256;
  int64_t at = due_q8(t, t->next_pulse);
  while (at < earliest_q8) {  // too late to set: skipped, and said so
    ++t->next_pulse;
    if (missed) ++*missed;
    at = due_q8(t, t->next_pulse);
  }
  *due = (uint64_t)((at + 128) >> 8);  // to the nearest tick
  return 1;
}

void sb_trigger_fired(sb_trigger* t) { ++t->next_pulse; }
