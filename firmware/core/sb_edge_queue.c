#include "sb_edge_queue.h"

#include <string.h>

void sb_edge_queue_init(sb_edge_queue* q) { memset(q, 0, sizeof *q); }

uint32_t sb_edge_queue_push(sb_edge_queue* q, uint8_t channel, uint8_t flags, uint64_t t_ticks) {
  uint32_t* counters = (channel & 0x80u) ? q->output_counter : q->input_counter;
  const uint32_t counter = counters[channel & (SB_MAX_CHANNELS - 1)]++;
  if (q->head - q->tail >= SB_EDGE_QUEUE_SIZE) {
    ++q->dropped;
    return counter;
  }
  sb_edge* e = &q->ring[q->head & (SB_EDGE_QUEUE_SIZE - 1)];
  e->channel = channel;
  e->flags = flags;
  e->counter = counter;
  e->t_ticks = t_ticks;
  q->head = q->head + 1;  // published after the edge is written
  return counter;
}

uint32_t sb_edge_queue_count(const sb_edge_queue* q) { return q->head - q->tail; }

uint32_t sb_edge_queue_pop(sb_edge_queue* q, sb_edge* out, uint32_t max) {
  uint32_t n = 0;
  while (n < max && q->tail != q->head) {
    out[n++] = q->ring[q->tail & (SB_EDGE_QUEUE_SIZE - 1)];
    q->tail = q->tail + 1;
  }
  return n;
}
